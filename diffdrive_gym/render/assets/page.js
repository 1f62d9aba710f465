/* page.js -- the live page: controls, the animation loop, the readout and the plots.
 *
 * Each frame (requestAnimationFrame) advances the simulation by the wall time elapsed
 * times the speed-up, in the env's control steps (agent.act, env.step: the env's own
 * step), and draws the robot between the last two steps. The headroom is the simulated
 * time per wall-clock second spent computing it (act + step), measured as it runs.
 *
 * What the readout and the plots show is the task's own readout (env.spec.readout: each
 * row an info quantity times a factor, with its label, format and unit), so the line
 * shows its cross-track error and the parking task its distance and heading to the goal;
 * a task with a goal (the reset option "goal") takes it from the goal inputs or a click
 * on the view, and a success (info.is_success) is shown as such.
 */
(function () {
"use strict";

const D = window.diffdrive, R = D.registry, draw = D.draw;
const $ = (id) => document.getElementById(id);
const page = R.page;
const WINDOW = 20;  // s of history in the plots
const TRAIL = 4000;  // points of trail kept
const BURST_STEPS = 200;  // the headroom: this many steps of a twin env, timed,
const BURST_EVERY = 2000;  // every this many ms while playing

draw.setPalette(R.layout.palette);

const state = {
    env: null, agent: null, observation: null, playing: false, done: null,
    simTime: 0, target: 0, lastWall: null, previous: null, current: null,
    trail: [], history: { t: [], readings: [], v1: [], v2: [] }, commands: [], ret: 0, view: null,
    twin: null, headroom: null, lastBurst: -Infinity, computedSteps: 0, frames: [], scale: 45,
};

function option(select, value, label, selected) {
    const element = document.createElement("option");
    element.value = value;
    element.textContent = label;
    if (selected) element.selected = true;
    select.appendChild(element);
}

function fillControls() {
    for (const id of D.envIds()) option($("env"), id, id, id === page.default_env);
    for (const d of page.d) option($("d"), d, d.toFixed(2), d === 0);
    for (const law of R.layout.hub_force_laws) option($("hub_force"), law, law, law === "wheel");
    for (const v of page.v_ref) option($("v_ref"), v, v.toFixed(1), v === page.default_v_ref);
}

/** The agents the page holds for the chosen env (the one chosen before, if it has it). */
function fillAgents() {
    const select = $("agent"), before = select.value, names = D.agentNamesFor($("env").value);
    select.innerHTML = "";
    const chosen = names.includes(before) ? before : names.includes(page.default_agent) ? page.default_agent : names[0];
    for (const name of names) option(select, name, page.agent_labels[name] || name, name === chosen);
}

/** What the chosen env takes: a goal (its inputs), v_ref, and what the start pose means. */
function fillTaskControls() {
    const spec = R.envs[$("env").value];
    $("goal-row").style.display = spec.reset_options.includes("goal") ? "" : "none";
    $("v_ref").disabled = !("v_ref" in spec.task);
    const relative = spec.reference in D.START_POSES;
    $("start-legend").textContent = relative ? "Start pose (from the reference's start)" : "Start pose (world frame)";
    $("x0-label").textContent = relative ? "along (m)" : "x (m)";
    $("y0-label").textContent = relative ? "offset, left (m)" : "y (m)";
    $("theta0-label").textContent = relative ? "heading error (rad)" : "heading (rad)";
}

function fillPaths() {
    const spec = R.envs[$("env").value], select = $("path");
    select.innerHTML = "";
    const names = Object.keys(spec.geometries);
    names.forEach((name) => option(select, name, name.replace(/_/g, " "), name === spec.default_geometry));
    $("path-row").style.display = names.length > 1 ? "" : "none";
}

function envDefaults() {
    // The chosen env's own latency and noise, as the controls start.
    const task = R.envs[$("env").value].task, latency = $("latency");
    for (const el of Array.from(latency.options)) if (el.dataset.drawn) el.remove();
    if (Array.isArray(task.action_delay)) {
        const value = task.action_delay.join(",");
        const el = document.createElement("option");
        el.value = value;
        el.textContent = `${task.action_delay[0]}-${task.action_delay[1]} steps (drawn)`;
        el.dataset.drawn = "1";
        latency.appendChild(el);
        latency.value = value;
    } else {
        latency.value = String(task.action_delay);
    }
    const own = Object.keys(task.observation_noise).length > 0;
    $("noise").value = own ? "1" : "0";
}

function outputs() {
    for (const id of ["K1", "K2"]) $(id).nextElementSibling.textContent = Number($(id).value).toFixed(3);
    const factor = Number($("noise").value);
    $("noise").nextElementSibling.textContent = factor === 0 ? "none" : `${factor}x`;
}

function kwargs() {
    const spec = R.envs[$("env").value], latency = $("latency").value;
    const factor = Number($("noise").value), noise = {};
    for (const [name, std] of Object.entries(page.noise)) {
        if (factor > 0 && spec.noise_quantities.includes(name)) noise[name] = factor * std;
    }
    const args = {
        hub_force: $("hub_force").value,
        params: Number($("d").value) === 0 ? {} : { d: Number($("d").value) },
        action_delay: latency.includes(",") ? latency.split(",").map(Number) : Number(latency),
        observation_noise: noise,
        motor_constant_bounds: page.motor_constant_bounds,
    };
    if ("v_ref" in spec.task) args.v_ref = Number($("v_ref").value);
    return args;
}

function note(text) { $("note").textContent = text || ""; }

/** A new env and agent from the controls, then a reset. */
function build() {
    state.playing = false;
    $("play").textContent = "Play";
    try {
        state.env = new D.Env($("env").value, kwargs());
    } catch (error) {
        state.env = null;
        note(`env: ${error.message}`);
        return;
    }
    try {
        state.agent = D.makeAgent($("agent").value, state.env);
        const twinEnv = new D.Env($("env").value, kwargs());
        state.twin = { env: twinEnv, agent: D.makeAgent($("agent").value, twinEnv), options: null };
        note("");
    } catch (error) {
        state.agent = null;
        state.twin = null;
        note(`${$("agent").value}: ${error.message}`);
    }
    reset();
}

function reset() {
    const env = state.env;
    if (!env) return;
    const options = { motor_constants: [Number($("K1").value), Number($("K2").value)] };
    if (R.envs[env.id].reset_options.includes("path")) options.path = $("path").value;
    if (R.envs[env.id].reset_options.includes("goal")) {
        options.goal = ["goal_x", "goal_y", "goal_theta"].map((id) => Number($(id).value));
    }
    options.initial_pose = startPose(env, options);
    if (state.twin) state.twin.options = options;
    try {
        const first = env.reset({ seed: 0, options });
        state.observation = first.observation;
    } catch (error) {
        note(`reset: ${error.message}`);
        return;
    }
    if (state.agent) state.agent.reset();
    state.done = null;
    state.success = false;
    state.simTime = state.target = 0;
    state.previous = snapshot();
    state.current = snapshot();
    state.trail = [state.current.pose[0], state.current.pose[1]];
    const info = env.info();
    state.history = { t: [0], readings: env.spec.readout.map((row) => [row.factor * info[row.quantity]]), v1: [0], v2: [0] };
    state.commands = [];
    state.ret = 0;
    makePlots(env.spec.readout);
    render(1);
}

/** One plot canvas per readout row (made again when the env changes). */
function makePlots(rows) {
    const box = $("plots"), key = rows.map((row) => row.quantity).join(",");
    if (box.dataset.rows === key) return;
    box.innerHTML = "";
    box.dataset.rows = key;
    for (const row of rows) {
        const canvas = document.createElement("canvas");
        canvas.id = `plot-${row.quantity}`;
        canvas.className = "plot";
        canvas.width = 760;
        canvas.height = 90;
        box.appendChild(canvas);
    }
}

/** The start pose of the controls: for a task that places its start relative to its
 * reference (D.START_POSES: offset to its left, heading error), moved `along` m along
 * its tangent; for another (the goal task) the pose in the world frame. */
function startPose(env, options) {
    if (!(env.spec.reference in D.START_POSES)) return ["x0", "y0", "theta0"].map((id) => Number($(id).value));
    const geometry = env.newGeometry(options);
    const along = Number($("x0").value), offset = Number($("y0").value);
    const pose = D.START_POSES[env.spec.reference](env.kernels, geometry, offset, Number($("theta0").value));
    const tangent = pose[2] - Number($("theta0").value);
    return [pose[0] + along * Math.cos(tangent), pose[1] + along * Math.sin(tangent), pose[2]];
}

function snapshot() {
    const env = state.env, L = R.layout, s = env.state;
    return { pose: [s[L.S_X], s[L.S_Y], s[L.S_THETA]], wheels: [s[L.S_PHI1], s[L.S_PHI2]], info: env.info() };
}

/** One control step: the agent's action on the env's step. */
function stepOnce() {
    const env = state.env;
    if (!env || !state.agent || state.done) return false;
    const action = state.agent.act(state.observation);
    const result = env.step(action);
    state.computedSteps += 1;
    state.observation = result.observation;
    state.previous = state.current;
    state.current = snapshot();
    state.simTime = env.time;
    state.ret += result.reward;
    state.lastReward = result.reward;
    state.trail.push(state.current.pose[0], state.current.pose[1]);
    if (state.trail.length > 2 * TRAIL) state.trail.splice(0, state.trail.length - 2 * TRAIL);
    // the voltages applied this step: the command of `delay` steps ago (0 V before it)
    const delay = env.memory[0][env.kernels.MEM_DELAY];
    state.commands.push([Math.min(Math.max(action[0], -1), 1), Math.min(Math.max(action[1], -1), 1)]);
    const applied = state.commands.length > delay ? state.commands[state.commands.length - 1 - delay] : [0, 0];
    if (state.commands.length > 16) state.commands.shift();
    const h = state.history, vMax = env.task.v_max;
    h.t.push(state.simTime);
    env.spec.readout.forEach((row, k) => h.readings[k].push(row.factor * result.info[row.quantity]));
    h.v1.push(applied[0] * vMax); h.v2.push(applied[1] * vMax);
    while (h.t.length > 2 && h.t[0] < state.simTime - WINDOW) {
        h.t.shift(); h.v1.shift(); h.v2.shift();
        for (const series of h.readings) series.shift();
    }
    if (result.terminated || result.truncated) {
        const reason = env.termination_reasons[result.info.termination_reason];
        state.success = result.info.is_success === true;
        state.done = state.success ? `success: ${reason} after ${state.simTime.toFixed(2)} s`
            : result.terminated ? `terminated: ${reason}` : "truncated: time limit";
        state.playing = false;
        $("play").textContent = "Play";
    }
    return true;
}

/** The headroom: simulated seconds per wall second of agent.act + env.step, timed on a
 * twin of the env and agent (same settings) so the run shown is not disturbed. */
function measureHeadroom() {
    const twin = state.twin;
    if (!twin) return;
    let observation = twin.env.reset({ seed: 0, options: twin.options }).observation;
    twin.agent.reset();
    const t0 = performance.now();
    for (let k = 0; k < BURST_STEPS; k++) {
        const result = twin.env.step(twin.agent.act(observation));
        observation = result.observation;
        if (result.terminated || result.truncated) {
            observation = twin.env.reset({ seed: 0, options: twin.options }).observation;
            twin.agent.reset();
        }
    }
    const seconds = (performance.now() - t0) / 1000;
    state.headroom = BURST_STEPS * twin.env.task.control_dt / Math.max(seconds, 1e-6);
}

function lerpAngle(a, b, w) { return a + w * (b - a); }

function render(alpha) {
    const env = state.env;
    if (!env) return;
    const canvas = $("world"), ctx = canvas.getContext("2d");
    const p = state.previous, c = state.current, w = Math.min(Math.max(alpha, 0), 1);
    const pose = [0, 1, 2].map((k) => lerpAngle(p.pose[k], c.pose[k], w));
    const wheels = [0, 1].map((k) => lerpAngle(p.wheels[k], c.wheels[k], w));
    const v = state.view = draw.view(canvas, [pose[0], pose[1]], state.scale);
    draw.clear(ctx, v);
    draw.grid(ctx, v);
    draw.shapes(ctx, v, env.drawing);
    draw.trail(ctx, v, state.trail);
    const dims = Object.assign({}, env.spec.robot, { d: env.params_nominal[R.layout.P_D] });
    draw.robot(ctx, v, pose, wheels, dims);
    const h = state.history;
    env.spec.readout.forEach((row, k) => {
        const canvas = $(`plot-${row.quantity}`);
        if (canvas) {
            draw.plot(canvas, h.t, [{ values: h.readings[k], colour: "#2563eb", label: row.label }],
                      { window: WINDOW, title: `${row.label} (${row.quantity.replace(/_/g, " ")})`, unit: row.unit,
                        scale: 1, min_range: 10 * 10 ** -draw.decimals(row.spec) });
        }
    });
    draw.plot($("plot-volts"), h.t, [{ values: h.v1, colour: "#ea7618", label: "V1" },
                                     { values: h.v2, colour: "#0f766e", label: "V2" }],
              { window: WINDOW, title: "motor voltages (applied)", unit: "V", scale: 1, min_range: 1 });
    readout();
}

function readout() {
    const env = state.env, info = state.current.info, fps = framesPerSecond();
    const headroom = state.headroom;
    const lines = [
        `t          ${state.simTime.toFixed(2)} s   (${env.id}, ${env.n_substeps} RK4 substeps/step)`,
        ...env.spec.readout.map((row) => `${row.label.padEnd(10)} ${draw.formatted(row.factor * info[row.quantity], row.spec)} ${row.unit}`),
        `K1 ${info.motor_constants[0].toFixed(3)}  K2 ${info.motor_constants[1].toFixed(3)}`,
        `reward     ${(state.lastReward || 0).toFixed(3)}   return ${state.ret.toFixed(1)}`,
        `frames     ${fps === null ? "-" : fps.toFixed(0)} /s`,
        `headroom   ${headroom === null ? "-" : Math.round(headroom)} simulated s per wall s (${BURST_STEPS} steps of a twin)`,
    ];
    if (state.done) lines.push(state.done);
    $("readout").textContent = lines.join("\n");
    const status = $("status");
    status.textContent = state.done || "";
    status.style.color = state.success ? draw.rgb(draw.palette.goal) : "";
    D.pageStats = { fps, headroom, simTime: state.simTime, steps: state.computedSteps, done: state.done, success: state.success };
}

function framesPerSecond() {
    const f = state.frames;
    if (f.length < 2) return null;
    return (f.length - 1) / ((f[f.length - 1] - f[0]) / 1000);
}

function frame(now) {
    state.frames.push(now);
    while (state.frames.length > 2 && state.frames[0] < now - 1000) state.frames.shift();
    if (state.playing && state.env) {
        const dt = state.env.task.control_dt;
        const wall = state.lastWall === null ? 0 : Math.min((now - state.lastWall) / 1000, 0.1);
        state.target += wall * Number($("speed").value);
        while (state.simTime + dt <= state.target && stepOnce()) { /* catch up */ }
        if (state.done) state.target = state.simTime;
        if (now - state.lastBurst > BURST_EVERY) { measureHeadroom(); state.lastBurst = now; }
        // shown one step behind: between the last two steps, at target - dt
        render((state.target - state.simTime) / dt);
    } else if (state.env) {
        readout();
    }
    state.lastWall = now;
    requestAnimationFrame(frame);
}

function wire() {
    $("play").addEventListener("click", () => {
        if (state.done) reset();
        state.playing = !state.playing;
        state.target = state.simTime;
        $("play").textContent = state.playing ? "Pause" : "Play";
    });
    $("step").addEventListener("click", () => {
        state.playing = false;
        $("play").textContent = "Play";
        if (stepOnce()) { state.target = state.simTime; render(1); }
    });
    $("reset").addEventListener("click", reset);
    for (const id of ["env", "agent", "d", "hub_force", "v_ref", "latency", "noise"]) {
        $(id).addEventListener("change", () => {
            if (id === "env") { fillAgents(); fillTaskControls(); fillPaths(); envDefaults(); }
            outputs();
            build();
        });
    }
    $("path").addEventListener("change", reset);
    for (const id of ["x0", "y0", "theta0", "goal_x", "goal_y", "goal_theta"]) $(id).addEventListener("change", reset);
    $("world").addEventListener("click", (event) => {
        // a goal task: the goal's position where the view was clicked (its heading kept)
        if (!state.env || !state.env.spec.reset_options.includes("goal") || !state.view) return;
        const canvas = $("world"), box = canvas.getBoundingClientRect(), v = state.view;
        const px = (event.clientX - box.left) * canvas.width / box.width;
        const py = (event.clientY - box.top) * canvas.height / box.height;
        $("goal_x").value = (v.centre[0] + (px - canvas.width / 2) / v.scale).toFixed(2);
        $("goal_y").value = (v.centre[1] - (py - canvas.height / 2) / v.scale).toFixed(2);
        reset();
    });
    for (const id of ["K1", "K2"]) {
        $(id).addEventListener("input", () => {
            // the true motor constants, changed at once (the agents never see them)
            outputs();
            if (state.env) state.env.params[0][R.layout[id === "K1" ? "P_K1" : "P_K2"]] = Number($(id).value);
        });
    }
    $("world").addEventListener("wheel", (event) => {
        event.preventDefault();
        state.scale = Math.min(Math.max(state.scale * Math.exp(-event.deltaY / 500), 5), 400);
        render(1);
    }, { passive: false });
}

fillControls();
fillAgents();
fillTaskControls();
fillPaths();
envDefaults();
outputs();
wire();
build();
D.page = {
    state, build, reset, stepOnce, render,
    play() { if (!state.playing) $("play").click(); },
    pause() { if (state.playing) $("play").click(); },
};
requestAnimationFrame(frame);
})();
