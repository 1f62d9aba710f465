/* agents.js -- the classical agents and the PPO policy for the diffdrive-gym page.
 *
 * Each agent is act() of its Python class, line by line (agents/open_loop.py, pid.py,
 * lqr.py, ppo.py with agents/residual.py and the command history of
 * diffdrive_gym/integrations/command_history.py; move_to_pose.py for the parking task),
 * with every number (gains, LQR design, network weights, VecNormalize statistics) taken
 * from the Python agent built for the same env (agents/export/javascript.py). float32 values are rounded where numpy rounds
 * them (Math.fround). Built by diffdrive.makeAgent(name, env) for a diffdrive.Env.
 */
(function (global) {
"use strict";

const diffdrive = global.diffdrive = global.diffdrive || {};
const registry = diffdrive.registry;
registry.agents = registry.agents || [];
registry.policies = registry.policies || {};

diffdrive.registerAgents = function (bundle) {
    const families = bundle.families || {};
    for (const spec of bundle.agents || []) {  // the family's decoders, shared by its specs
        Object.assign(spec.settings, families[spec.family] || {});
        registry.agents.push(spec);
    }
    Object.assign(registry.policies, bundle.policies || {});
};

function fail(message) { throw new RangeError(message); }
const f32 = Math.fround;
const clip = (x, lo, hi) => Math.min(Math.max(x, lo), hi);

/* ------------------------------------------------------------------ shared parts */

/** The observation terms' decoders (diffdrive_gym.engine.terms), by name:
 * decode(value, params, speed_scale, r). */
const DECODE = {
    scaled: (o, params) => o * params.scale,
    unscaled: (o) => o,
    relative_speed: (o, params, speedScale) => (1.0 + o) * speedScale,
    wheel_rate: (o, params, speedScale, r) => o * (speedScale / r),
    wheel_rate_per_scale: (o, params, speedScale, r) => o * (params.scale / r),
};

/** Each term of `terms` with a decoder, decoded from obs[k]: name -> SI value. */
function decodeValues(obs, terms, speedScale, r) {
    const values = {};
    terms.forEach((term, k) => {
        if (term.decode !== null) values[term.name] = DECODE[term.decode](obs[k], term.params, speedScale, r);
    });
    return values;
}

function finiteRow(name, row, n) {
    if (!row || row.length !== n || !Array.prototype.every.call(row, Number.isFinite)) {
        fail(`${name} must be ${n} finite numbers`);
    }
}

/** agents.base.decode: the observation in SI units, term by term. */
function decode(obs, settings) {
    finiteRow("obs (the single env's observation)", obs, settings.decoders.length);
    const index = {};
    settings.decoders.forEach((term, k) => { index[term.name] = k; });
    const values = decodeValues(obs, settings.decoders, settings.v_ref, settings.params.r);
    return {
        cross_track_error: values.cross_track_error,
        heading_error: Math.atan2(obs[index.sin_heading_error], obs[index.cos_heading_error]),
        speed: values.speed_error,
        yaw_rate: values.yaw_rate,
        wheel_rates: [values.wheel_rate_1, values.wheel_rate_2],
        currents: [values.current_1, values.current_2],
        previous_action: [values.previous_action_1, values.previous_action_2],
        cross_track_integral: values.cross_track_integral,
        values,
    };
}

/** The parking task's decoding (diffdrive_gym.tasks.parking.decoding.GoalDecoder) of
 * one goal-env Dict observation {observation, achieved_goal, desired_goal}: the goal in
 * the robot's frame (goal_forward, goal_left m, goal_heading rad), its own readings. */
function decodeGoal(obs, settings) {
    const g = settings.goal;
    if (!obs || !obs.observation || !obs.achieved_goal || !obs.desired_goal) {
        fail("obs must be the goal env's Dict observation (observation, achieved_goal, desired_goal)");
    }
    finiteRow("obs.observation", obs.observation, g.n_own);
    finiteRow("obs.achieved_goal", obs.achieved_goal, g.goal_size);
    finiteRow("obs.desired_goal", obs.desired_goal, g.goal_size);
    const P = g.position_scale, a = obs.achieved_goal, d = obs.desired_goal;
    const pose = [a[0] * P, a[1] * P, Math.atan2(a[3], a[2])];
    const goal = [d[0] * P, d[1] * P, Math.atan2(d[3], d[2])];
    const dx = goal[0] - pose[0], dy = goal[1] - pose[1];
    const c = Math.cos(pose[2]), s = Math.sin(pose[2]), turn = goal[2] - pose[2];
    const values = decodeValues(obs.observation, settings.decoders.slice(0, g.n_own), g.speed_scale,
                                settings.params.r);
    return {
        goal_forward: c * dx + s * dy, goal_left: -s * dx + c * dy,
        goal_heading: Math.atan2(Math.sin(turn), Math.cos(turn)),
        speed: values.speed, yaw_rate: values.yaw_rate,
        wheel_rates: [values.wheel_rate_1, values.wheel_rate_2],
        currents: [values.current_1, values.current_2],
        previous_action: [values.previous_action_1, values.previous_action_2],
        pose, goal, values,
    };
}

/** agents.base.curvature_ahead: the path's curvature `distance` m ahead (np.interp in
 * the preview), or null on the line task. */
function curvatureAhead(m, settings, distance) {
    if (!("curvature" in m.values)) return null;
    const xs = [], ys = [];
    for (const [name, ahead] of settings.curvature_preview) {
        if (name in m.values) { xs.push(ahead); ys.push(m.values[name]); }
    }
    if (distance <= xs[0]) return ys[0];
    if (distance >= xs[xs.length - 1]) return ys[ys.length - 1];
    let k = 1;
    while (xs[k] < distance) k++;
    const slope = (ys[k] - ys[k - 1]) / (xs[k] - xs[k - 1]);
    return slope * (distance - xs[k - 1]) + ys[k - 1];
}

/** agents.base.Integrator. */
class Integrator {
    constructor(spec) {
        this.dt = spec.dt;
        this.limit = spec.limit;
        this.band = spec.band === null ? Infinity : spec.band;
        this.reset();
    }
    reset() { this.value = 0.0; this.started = false; }
    update(x) {
        if (this.started && Math.abs(x) <= this.band) {
            this.value = Math.min(Math.max(this.value + x * this.dt, -this.limit), this.limit);
        }
        this.started = true;
        return this.value;
    }
}

/** Agent.to_action: volts / v_max clipped to [-1, 1], float32. */
function toAction(volts, settings) {
    return Float32Array.from(volts, (v) => clip(v / settings.v_max, -1, 1));
}

/* ------------------------------------------------------------------ the agents */

class OpenLoop {
    constructor(spec) { this.settings = spec.settings; this.action = Float32Array.from(spec.action); }
    reset() {}
    act(obs) { decode(obs, this.settings); return Float32Array.from(this.action); }
}

class PID {
    constructor(spec) {
        this.settings = spec.settings;
        this.gains = spec.gains;
        this.crossTrack = new Integrator(spec.cross_track_integral);
        this.speed = new Integrator(spec.speed_integral);
    }
    reset() { this.crossTrack.reset(); this.speed.reset(); }
    act(obs) {
        const s = this.settings, g = this.gains, m = decode(obs, s), vRef = s.v_ref;
        const integral = this.crossTrack.update(m.cross_track_error);
        const limit = Math.sin(g.max_heading);
        const demand = -(g.lateral_p * m.cross_track_error + g.lateral_i * integral) / (g.lateral_d * vRef);
        let yawRate = g.lateral_d * (Math.min(Math.max(demand, -limit), limit) - Math.sin(m.heading_error));
        const curvature = curvatureAhead(m, s, g.curvature_lead);
        if (curvature !== null) yawRate += vRef * curvature;
        const speedError = m.speed - vRef;
        const speedIntegral = this.speed.update(speedError);
        const speed = vRef - g.speed_p * speedError - g.speed_i * speedIntegral;
        const halfTrack = s.params.w * yawRate;
        const rates = [(speed + halfTrack) / s.params.r, (speed - halfTrack) / s.params.r];
        return toAction([s.params.K1 * rates[0], s.params.K2 * rates[1]], s);
    }
}

class LQR {
    constructor(spec, settings) {
        this.settings = settings || spec.settings;
        this.design = spec;
        this.crossTrack = new Integrator(spec.cross_track_integral);
        this.speed = new Integrator(spec.speed_integral);
        this.z = new Float64Array(8);
    }
    reset() { this.crossTrack.reset(); this.speed.reset(); }
    act(obs) {
        const s = this.settings, d = this.design, m = decode(obs, s), z = this.z;
        const curvature = curvatureAhead(m, s, d.curvature_lead);
        z[0] = m.cross_track_error;
        z[1] = m.heading_error;
        let turn = null;
        if (curvature === null) {
            z[2] = m.wheel_rates[0] - d.rate0[0];
            z[3] = m.wheel_rates[1] - d.rate0[1];
        } else {  // Agent.turn_wheel_rates
            const half = s.params.w * s.v_ref * curvature / s.params.r;
            turn = [half, -half];
            z[2] = m.wheel_rates[0] - (d.rate0[0] + turn[0]);
            z[3] = m.wheel_rates[1] - (d.rate0[1] + turn[1]);
        }
        z[4] = m.currents[0] - d.current0[0];
        z[5] = m.currents[1] - d.current0[1];
        z[6] = this.crossTrack.update(m.cross_track_error);
        z[7] = this.speed.update(m.speed - s.v_ref);
        const volts = [0, 1].map((i) => {
            let feedback = 0;
            for (let j = 0; j < 8; j++) feedback += d.gain[i][j] * z[j];
            const base = turn === null ? d.volts0[i] : d.volts0[i] + s.params[i === 0 ? "K1" : "K2"] * turn[i];
            return base - feedback;
        });
        return toAction(volts, s);
    }
}

/** The policy's network (agents.export.policy_weights.PolicyWeights.act). */
class Network {
    constructor(policy) {
        const decode64 = diffdrive.decodeFloat64, decode32 = diffdrive.decodeFloat32;
        this.policy = policy;
        this.mean = decode64(policy.obs_mean);
        this.scale = decode64(policy.obs_scale);
        this.clip = policy.obs_clip === null ? Infinity : policy.obs_clip;
        this.layers = policy.layers.map((layer) => ({
            ...layer, weight: decode32(layer.weight), bias: decode32(layer.bias),
        }));
        const width = Math.max(policy.n_obs, ...policy.layers.map((l) => l.n_out));
        this.x = new Float32Array(width);
        this.y = new Float32Array(width);
    }
    act(input) {
        const p = this.policy;
        let x = this.x, y = this.y;
        for (let i = 0; i < p.n_obs; i++) {  // VecNormalize, in float64, then float32
            x[i] = p.normalize ? clip((input[i] - this.mean[i]) * this.scale[i], -this.clip, this.clip) : input[i];
        }
        for (const layer of this.layers) {
            const w = layer.weight, b = layer.bias;
            for (let i = 0; i < layer.n_out; i++) {
                let sum = b[i];
                const row = i * layer.n_in;
                for (let j = 0; j < layer.n_in; j++) sum += w[row + j] * x[j];
                const v = f32(sum);
                y[i] = layer.activation === "tanh" ? Math.tanh(v)
                    : layer.activation === "relu" ? Math.max(v, 0)
                    : layer.activation === "elu" ? (v > 0 ? v : f32(layer.alpha) * Math.expm1(v))
                    : layer.activation === "leaky_relu" ? (v >= 0 ? v : f32(layer.alpha) * v)
                    : v;
            }
            [x, y] = [y, x];
        }
        const action = new Float32Array(2);
        for (let i = 0; i < 2; i++) action[i] = clip(p.squash ? Math.tanh(x[i]) : x[i], -1, 1);
        return action;
    }
}

class PPO {
    constructor(spec, env) {
        const policy = registry.policies[spec.policy];
        if (!policy) fail(`the page holds no PPO policy ${spec.policy}`);
        const trained = policy.trained, task = env.task;
        const differ = ["v_ref", "v_max", "control_dt"].filter((k) => trained[k] !== null && trained[k] !== task[k]);
        if (differ.length) {
            fail(`the policy ${spec.policy} was trained on ${trained.env_id} with ` +
                 differ.map((k) => `${k}=${trained[k]}`).join(", ") + "; this env has " +
                 differ.map((k) => `${k}=${task[k]}`).join(", "));
        }
        if (env.observation_groups) {
            // the hook of agents/export/javascript.py shipped_policy_or_none: a goal env's
            // policy takes the Dict; its input order is to be ported here first
            fail(`the page's PPO agent takes a Box observation; ${env.id}'s is a Dict`);
        }
        this.settings = spec.settings;
        this.network = new Network(policy);
        this.history = spec.command_history;
        this.scale = spec.residual_scale;
        this.base = spec.base ? new LQR(spec.base, spec.settings) : null;
        this.commands = new Float32Array(2 * (this.history + 1));  // newest first
        this.input = new Float32Array(policy.n_obs);
    }
    reset() {
        this.commands.fill(0);
        if (this.base) this.base.reset();
    }
    act(obs) {
        const n = obs.length, input = this.input;
        decode(obs, this.settings);
        input.set(obs);
        let base = null, at = n;
        if (this.base) {
            base = this.base.act(obs);
            input.set(base, at);
            at += 2;
        }
        if (this.history) input.set(this.commands.subarray(2), at);  // CommandBuffer.older
        const output = this.network.act(input);
        if (this.history) {  // CommandBuffer.push
            this.commands.copyWithin(2, 0, 2 * this.history);
            this.commands[0] = clip(output[0], -1, 1);
            this.commands[1] = clip(output[1], -1, 1);
        }
        if (!base) return output;
        const scale = f32(this.scale);  // agents.residual.compose, float32 throughout
        return Float32Array.from([0, 1], (i) =>
            clip(f32(base[i] + f32(scale * clip(output[i], -1, 1))), -1, 1));
    }
}

/** numpy's angle wrap of agents.move_to_pose.wrap, (a + pi) % 2pi - pi (numpy's %: the
 * remainder takes the divisor's sign). */
function wrap(angle) {
    const period = 2.0 * Math.PI;
    let rest = (angle + Math.PI) % period;
    if (rest !== 0 && rest < 0) rest += period;
    return rest - Math.PI;
}

/** agents.move_to_pose.MoveToPoseAgent for one observation: the polar-coordinate
 * posture law on a wheel-rate PI loop (see its docstring), its memory one row's. */
class MoveToPose {
    constructor(spec) {
        this.settings = spec.settings;
        this.gains = spec.gains;
        this.stopDistance = spec.stop_distance;
        this.stopHeading = spec.stop_heading;
        this.reset();
    }
    reset() {
        this.direction = 0;
        this.aligning = false;
        this.speed = 0.0;
        this.integral = [0.0, 0.0];
        this.started = false;
    }
    /** MoveToPoseAgent._commands: the law's speed (m/s) and yaw rate (rad/s). */
    commands(forward, left, heading) {
        const g = this.gains;
        const rho = Math.hypot(forward, left);
        let alpha = Math.atan2(left, forward);
        if (this.direction === 0) this.direction = Math.abs(alpha) <= 0.5 * Math.PI ? 1.0 : -1.0;
        const rear = wrap(alpha - Math.PI), limit = 0.5 * Math.PI + g.reverse_hysteresis;
        if (this.direction > 0 && Math.abs(alpha) > limit) this.direction = -1.0;
        if (this.direction < 0 && Math.abs(rear) > limit) this.direction = 1.0;
        if (this.direction < 0) alpha = rear;
        const beta = wrap(heading - alpha);
        let speed = this.direction * g.k_rho * rho;
        let yawRate = g.k_alpha * alpha + g.k_beta * beta;
        this.aligning = this.aligning ? rho < 2.0 * g.align_distance : rho < g.align_distance;
        if (this.aligning) {
            speed = g.k_rho * forward;
            yawRate = g.k_heading * heading;
        }
        const parked = rho <= this.stopDistance && Math.abs(heading) <= this.stopHeading;
        return parked ? [0.0, 0.0] : [speed, yawRate];
    }
    /** MoveToPoseAgent._volts and to_action. */
    act(obs) {
        const g = this.gains, s = this.settings, m = decodeGoal(obs, s);
        let [speed, yawRate] = this.commands(m.goal_forward, m.goal_left, m.goal_heading);
        const scale = Math.max(1.0, Math.max(Math.abs(speed) / g.max_speed, Math.abs(yawRate) / g.max_yaw_rate));
        speed /= scale;
        yawRate /= scale;
        const step = g.max_acceleration * s.control_dt;
        speed = this.speed + clip(speed - this.speed, -step, step);
        this.speed = speed;
        const halfTrack = s.params.w * yawRate;
        const target = [(speed + halfTrack) / s.params.r, (speed - halfTrack) / s.params.r];
        const bound = g.max_wheel_correction / g.wheel_i, K = [s.params.K1, s.params.K2];
        const volts = [0, 1].map((i) => {
            const error = target[i] - m.wheel_rates[i];
            if (this.started) this.integral[i] = clip(this.integral[i] + error * s.control_dt, -bound, bound);
            return K[i] * (target[i] + g.wheel_p * error + g.wheel_i * this.integral[i]);
        });
        this.started = true;
        return toAction(volts, s);
    }
}

const CLASSES = { open_loop: OpenLoop, pid: PID, lqr: LQR, ppo: PPO, move_to_pose: MoveToPose };
diffdrive.agentNames = () => Object.keys(CLASSES);
/** The agents the page holds for env `id` (its task family's), in CLASSES' order. */
diffdrive.agentNamesFor = (id) => {
    const family = registry.envs[id].agent_family;
    const held = new Set(registry.agents.filter((s) => s.family === family).map((s) => s.agent));
    return Object.keys(CLASSES).filter((name) => held.has(name));
};

function sameNumbers(a, b) {
    return a.length === b.length && a.every((v, k) => v === b[k]);
}

/** make_agent(name, env=env): the agent built for this env's task family, nominal robot,
 * hub-force law and v_ref (the page holds the designs it offers). */
diffdrive.makeAgent = function (name, env) {
    if (!(name in CLASSES)) fail(`unknown agent ${JSON.stringify(name)}; the page offers ${JSON.stringify(Object.keys(CLASSES))}`);
    const params = Array.from(env.params_nominal);
    const candidates = registry.agents.filter((s) => s.agent === name && s.family === env.spec.agent_family);
    const vRef = env.task.v_ref === undefined ? null : env.task.v_ref;  // null: no target speed
    const spec = candidates.find((s) => s.hub_force === env.hub_force && s.v_ref === vRef
        && sameNumbers(s.params, params) && (s.env === undefined || s.env === env.id));
    if (!spec) {
        const offered = candidates.map((s) => `hub_force=${s.hub_force} v_ref=${s.v_ref} params=${JSON.stringify(s.params)}`);
        fail(`the page holds no ${name} agent for ${env.id} with hub_force=${env.hub_force}, ` +
             `v_ref=${vRef}, params=${JSON.stringify(params)}; it holds: ${offered.join("; ")}`);
    }
    return name === "ppo" ? new PPO(spec, env) : new CLASSES[name](spec);
};

})(typeof window !== "undefined" ? window : globalThis);
