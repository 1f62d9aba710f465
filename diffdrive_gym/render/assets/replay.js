/* replay.js -- recorded episodes side by side (diffdrive_gym.render.replay.write_replay).
 *
 * window.diffdriveReplay = {title, episodes: [{label, case, dt, n, poses, wheel_angles,
 * actions, cross_track_errors, speeds, rewards, readings (base64 float32), drawing,
 * robot, readout, success, summary}]}: the episodes of the chosen case are drawn in one
 * panel each (the task's drawing: its line, path or goal), at the slider's time, with
 * the task's readout rows in the caption and its first row plotted (a record without
 * readout: its cross-track error); play advances it at the chosen speed.
 */
(function () {
"use strict";

const data = window.diffdriveReplay, draw = window.diffdrive.draw;
const decode = window.diffdrive.decodeFloat32;
const $ = (id) => document.getElementById(id);
const COLOURS = ["#2563eb", "#ea7618", "#0f766e", "#9333ea", "#dc2626", "#475569", "#ca8a04"];
draw.setPalette(data.palette);

for (const e of data.episodes) {
    for (const name of ["poses", "wheel_angles", "actions", "cross_track_errors", "speeds", "rewards", "readings"]) e[name] = decode(e[name]);
    if (!e.readout || !e.readout.length) {  // a record without readout rows
        e.readout = [{ label: "cross-track", quantity: "cross_track_error", factor: 1, spec: "+.3f", unit: "m" }];
        e.readings = e.cross_track_errors;
    }
}

/** Row r of episode e's readout at step k. */
function reading(e, k, r) { return e.readings[k * e.readout.length + r]; }
const cases = [...new Set(data.episodes.map((e) => e.case))];
const state = { playing: false, step: 0, last: null, panels: [] };
cases.forEach((name, k) => {
    const el = document.createElement("option");
    el.value = String(k);
    el.textContent = name || "(episode)";
    $("case").appendChild(el);
});

function episodesOf(k) { return data.episodes.filter((e) => e.case === cases[k]); }

function build() {
    const grid = $("panels");
    grid.innerHTML = "";
    state.panels = episodesOf(Number($("case").value)).map((episode, k) => {
        const figure = document.createElement("figure");
        const caption = document.createElement("figcaption");
        const canvas = document.createElement("canvas");
        canvas.width = 460;
        canvas.height = 300;
        figure.append(caption, canvas);
        grid.appendChild(figure);
        return { episode, canvas, caption, colour: COLOURS[k % COLOURS.length] };
    });
    const n = Math.max(...state.panels.map((p) => p.episode.n));
    $("time").max = String(n);
    state.step = Math.min(state.step, n);
    $("time").value = String(state.step);
    render();
}

function render() {
    const step = state.step;
    let dt = 0.05;
    for (const panel of state.panels) {
        const e = panel.episode, k = Math.min(step, e.n);
        dt = e.dt;
        const pose = [e.poses[3 * k], e.poses[3 * k + 1], e.poses[3 * k + 2]];
        const ctx = panel.canvas.getContext("2d");
        const v = draw.view(panel.canvas, [pose[0], pose[1]], 45);
        draw.clear(ctx, v);
        draw.grid(ctx, v);
        draw.shapes(ctx, v, e.drawing);
        const trail = [];
        for (let i = 0; i <= k; i++) trail.push(e.poses[3 * i], e.poses[3 * i + 1]);
        draw.trail(ctx, v, trail);
        draw.robot(ctx, v, pose, [e.wheel_angles[2 * k], e.wheel_angles[2 * k + 1]], e.robot);
        const ended = k === e.n ? (e.success ? " (success)" : e.terminated ? " (terminated)"
            : e.truncated ? " (time limit)" : "") : "";
        const rows = e.readout.map((row, r) => `${row.label} ${draw.formatted(reading(e, k, r), row.spec)} ${row.unit}`);
        if ("mean_abs_cte_m" in e.summary) rows.push(`mean |e| ${(100 * e.summary.mean_abs_cte_m).toFixed(2)} cm`);
        panel.caption.innerHTML = `<b style="color:${panel.colour}">${e.label}</b>: ${rows.join(", ")}, ` +
            `return ${e.summary.return.toFixed(1)}${ended}`;
    }
    $("clock").textContent = `t = ${(step * dt).toFixed(2)} s`;
    const longest = state.panels.reduce((a, p) => (p.episode.n > a.episode.n ? p : a), state.panels[0]);
    const t = Array.from({ length: longest.episode.n + 1 }, (_, i) => i * dt).slice(0, step + 1);
    const first = longest.episode.readout[0];
    draw.plot($("plot-error"), t, state.panels.map((p) => ({
        values: Array.from({ length: Math.min(step, p.episode.n) + 1 }, (_, k) => reading(p.episode, k, 0)),
        colour: p.colour, label: p.episode.label,
    })), { window: Math.max(longest.episode.n * dt, 1), title: `${first.label} (${first.quantity.replace(/_/g, " ")})`,
           unit: first.unit, scale: 1, min_range: 0.01 });
}

function frame(now) {
    if (state.playing && state.last !== null) {
        const dt = state.panels.length ? state.panels[0].episode.dt : 0.05;
        state.clock = (state.clock || 0) + (now - state.last) / 1000 * Number($("speed").value);
        const advance = Math.floor(state.clock / dt);
        if (advance > 0) {
            state.clock -= advance * dt;
            state.step = Math.min(state.step + advance, Number($("time").max));
            $("time").value = String(state.step);
            if (state.step >= Number($("time").max)) { state.playing = false; $("play").textContent = "Play"; }
            render();
        }
    }
    state.last = now;
    requestAnimationFrame(frame);
}

$("case").addEventListener("change", () => { state.step = 0; build(); });
$("time").addEventListener("input", () => { state.step = Number($("time").value); render(); });
$("play").addEventListener("click", () => {
    if (state.step >= Number($("time").max)) state.step = 0;
    state.playing = !state.playing;
    state.clock = 0;
    $("play").textContent = state.playing ? "Pause" : "Play";
});
build();
window.diffdrive.replayPage = { state, render, build, cases };
requestAnimationFrame(frame);
})();
