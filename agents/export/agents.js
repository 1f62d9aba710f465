/* agents.js -- the classical agents and the PPO policy for the diffdrive-gym page.
 *
 * Each agent is act() of its Python class, line by line (agents/open_loop.py, pid.py,
 * lqr.py, ppo.py with agents/residual.py and the command history of
 * diffdrive_gym/integrations/command_history.py), with every number (gains, LQR design,
 * network weights, VecNormalize statistics) taken from the Python agent built for the
 * same env (agents/export/javascript.py). float32 values are rounded where numpy rounds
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

/** agents.base.decode: the observation in SI units, term by term. */
function decode(obs, settings) {
    if (!obs || obs.length !== settings.decoders.length || !Array.prototype.every.call(obs, Number.isFinite)) {
        fail(`obs must be the single env's observation, ${settings.decoders.length} finite numbers`);
    }
    const values = {}, index = {};
    settings.decoders.forEach((term, k) => {
        index[term.name] = k;
        const o = obs[k];
        if (term.decode === "scaled") values[term.name] = o * term.params.scale;
        else if (term.decode === "unscaled") values[term.name] = o;
        else if (term.decode === "relative_speed") values[term.name] = (1.0 + o) * settings.v_ref;
        else if (term.decode === "wheel_rate") values[term.name] = o * (settings.v_ref / settings.params.r);
    });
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

const CLASSES = { open_loop: OpenLoop, pid: PID, lqr: LQR, ppo: PPO };
diffdrive.agentNames = () => Object.keys(CLASSES);

function sameNumbers(a, b) {
    return a.length === b.length && a.every((v, k) => v === b[k]);
}

/** make_agent(name, env=env): the agent built for this env's task family, nominal robot,
 * hub-force law and v_ref (the page holds the designs it offers). */
diffdrive.makeAgent = function (name, env) {
    if (!(name in CLASSES)) fail(`unknown agent ${JSON.stringify(name)}; the page offers ${JSON.stringify(Object.keys(CLASSES))}`);
    const params = Array.from(env.params_nominal);
    const candidates = registry.agents.filter((s) => s.agent === name && s.family === env.spec.agent_family);
    const spec = candidates.find((s) => s.hub_force === env.hub_force && s.v_ref === env.task.v_ref
        && sameNumbers(s.params, params) && (s.env === undefined || s.env === env.id));
    if (!spec) {
        const offered = candidates.map((s) => `hub_force=${s.hub_force} v_ref=${s.v_ref} params=${JSON.stringify(s.params)}`);
        fail(`the page holds no ${name} agent for ${env.id} with hub_force=${env.hub_force}, ` +
             `v_ref=${env.task.v_ref}, params=${JSON.stringify(params)}; it holds: ${offered.join("; ")}`);
    }
    return name === "ppo" ? new PPO(spec, env) : new CLASSES[name](spec);
};

})(typeof window !== "undefined" ? window : globalThis);
