/* draw.js -- the robot and its task on a canvas, as diffdrive_gym/render/renderer.py draws
 * them (same palette, same robot: body, wheels with tread at r sin(phi), axle, heading
 * chevron), for the live page and the replay page.
 *
 * A task's drawing arrives as shapes (diffdrive_gym.render.web.drawing_shapes); SHAPES
 * draws each kind: a new kind (a goal pose, a parking bay) is one entry here and one
 * writer in web.py.
 */
(function (global) {
"use strict";

const diffdrive = global.diffdrive = global.diffdrive || {};
const TREAD_STRIPES = 10;
let palette = {
    background: [247, 248, 250], grid: [226, 230, 236], line: [234, 118, 24],
    trail: [37, 99, 235], body: [51, 65, 85], body_edge: [15, 23, 42], body_mark: [226, 232, 240],
    shadow: [222, 226, 232], wheel: [28, 28, 32], tread: [190, 190, 198], text: [15, 23, 42],
    goal: [22, 163, 74],
};
const rgb = (c, alpha) => alpha === undefined ? `rgb(${c[0]},${c[1]},${c[2]})` : `rgba(${c[0]},${c[1]},${c[2]},${alpha})`;
const blend = (a, b, w) => a.map((v, k) => Math.round(v + w * (b[k] - v)));

/** A view of the world: `centre` (m) at the canvas centre, `scale` px per m, y up. */
function view(canvas, centre, scale) {
    const cx = canvas.width / 2, cy = canvas.height / 2;
    return {
        canvas, centre, scale,
        x: (x) => cx + (x - centre[0]) * scale,
        y: (y) => cy - (y - centre[1]) * scale,
        halfWidth: cx / scale, halfHeight: cy / scale,
    };
}

function clear(ctx, v) {
    ctx.fillStyle = rgb(palette.background);
    ctx.fillRect(0, 0, v.canvas.width, v.canvas.height);
}

function grid(ctx, v) {
    const step = v.scale > 25 ? 1 : v.scale > 5 ? 5 : 25;
    ctx.strokeStyle = rgb(palette.grid);
    ctx.lineWidth = 1;
    ctx.beginPath();
    const x0 = Math.floor((v.centre[0] - v.halfWidth) / step) * step;
    for (let x = x0; x <= v.centre[0] + v.halfWidth; x += step) {
        ctx.moveTo(v.x(x), 0);
        ctx.lineTo(v.x(x), v.canvas.height);
    }
    const y0 = Math.floor((v.centre[1] - v.halfHeight) / step) * step;
    for (let y = y0; y <= v.centre[1] + v.halfHeight; y += step) {
        ctx.moveTo(0, v.y(y));
        ctx.lineTo(v.canvas.width, v.y(y));
    }
    ctx.stroke();
}

function points(shape) {
    if (!shape.decoded) shape.decoded = diffdrive.decodeFloat64(shape.points);
    return shape.decoded;
}

/** The drawers of the task's shapes, by kind. */
const SHAPES = {
    line(ctx, v, shape) {  // the infinite line through `point` along `heading`
        const [px, py] = shape.point, dx = Math.cos(shape.heading), dy = Math.sin(shape.heading);
        const along = (v.centre[0] - px) * dx + (v.centre[1] - py) * dy;
        const reach = Math.hypot(v.halfWidth, v.halfHeight) * 1.2;
        ctx.strokeStyle = rgb(palette.line);
        ctx.lineWidth = 3;
        ctx.beginPath();
        ctx.moveTo(v.x(px + (along - reach) * dx), v.y(py + (along - reach) * dy));
        ctx.lineTo(v.x(px + (along + reach) * dx), v.y(py + (along + reach) * dy));
        ctx.stroke();
        ctx.fillStyle = rgb(palette.line);  // chevrons every metre: the direction of travel
        const first = Math.ceil(along - reach);
        for (let k = first; k < along + reach; k++) {
            const x = px + (k + 0.5) * dx, y = py + (k + 0.5) * dy, s = 0.08;
            ctx.beginPath();
            ctx.moveTo(v.x(x + s * dx), v.y(y + s * dy));
            ctx.lineTo(v.x(x - s * dx - s * dy), v.y(y - s * dy + s * dx));
            ctx.lineTo(v.x(x - s * dx + s * dy), v.y(y - s * dy - s * dx));
            ctx.fill();
        }
    },
    polyline(ctx, v, shape) {  // a path's samples
        const p = points(shape);
        ctx.strokeStyle = rgb(palette.line);
        ctx.lineWidth = 3;
        ctx.beginPath();
        for (let k = 0; k < p.length; k += 2) {
            if (k === 0) ctx.moveTo(v.x(p[0]), v.y(p[1]));
            else ctx.lineTo(v.x(p[k]), v.y(p[k + 1]));
        }
        if (shape.closed) ctx.closePath();
        ctx.stroke();
    },
    pose(ctx, v, shape) {  // a goal pose, as render/world.py's _draw_pose_marker draws it:
        // a ring of the marker's radius (at least 6 px), a dot, an arrow 0.4 m along theta
        const [x, y, theta] = shape.pose, colour = rgb(palette.goal);
        const cx = v.x(x), cy = v.y(y);
        const tx = v.x(x + 0.4 * Math.cos(theta)), ty = v.y(y + 0.4 * Math.sin(theta));
        ctx.strokeStyle = colour;
        ctx.fillStyle = colour;
        ctx.lineWidth = 2;
        ctx.beginPath();
        ctx.arc(cx, cy, Math.max(shape.radius * v.scale, 6), 0, 2 * Math.PI);
        ctx.stroke();
        ctx.beginPath();
        ctx.arc(cx, cy, 3, 0, 2 * Math.PI);
        ctx.fill();
        ctx.lineWidth = 3;
        ctx.beginPath();
        ctx.moveTo(cx, cy);
        ctx.lineTo(tx, ty);
        ctx.stroke();
        const length = Math.max(Math.hypot(tx - cx, ty - cy), 1e-9);
        const dx = (tx - cx) / length, dy = (ty - cy) / length;
        ctx.beginPath();
        ctx.moveTo(tx, ty);
        ctx.lineTo(tx - 10 * dx - 6 * dy, ty - 10 * dy + 6 * dx);
        ctx.lineTo(tx - 10 * dx + 6 * dy, ty - 10 * dy - 6 * dx);
        ctx.closePath();
        ctx.fill();
    },
};

function shapes(ctx, v, list) {
    for (const shape of list) {
        const drawer = SHAPES[shape.shape];
        if (!drawer) throw new Error(`draw.js cannot draw shape ${JSON.stringify(shape.shape)}`);
        drawer(ctx, v, shape);
    }
}

/** The recent path of Cw, `xy` a flat [x0, y0, x1, y1, ...] array, fading with age. */
function trail(ctx, v, xy, colour) {
    const n = xy.length / 2;
    if (n < 2) return;
    const base = colour || palette.trail;
    ctx.lineWidth = 2.5;
    const chunks = 8;
    for (let c = 0; c < chunks; c++) {
        const from = Math.floor((c * (n - 1)) / chunks), to = Math.floor(((c + 1) * (n - 1)) / chunks);
        if (to <= from) continue;
        ctx.strokeStyle = rgb(blend(palette.background, base, 0.25 + 0.75 * (c + 1) / chunks));
        ctx.beginPath();
        ctx.moveTo(v.x(xy[2 * from]), v.y(xy[2 * from + 1]));
        for (let k = from + 1; k <= to; k++) ctx.lineTo(v.x(xy[2 * k]), v.y(xy[2 * k + 1]));
        ctx.stroke();
    }
}

function polygon(ctx, v, pose, body, fill, stroke) {
    const [x, y, theta] = pose, c = Math.cos(theta), s = Math.sin(theta);
    ctx.beginPath();
    body.forEach(([bx, by], k) => {
        const wx = x + c * bx - s * by, wy = y + s * bx + c * by;
        if (k === 0) ctx.moveTo(v.x(wx), v.y(wy)); else ctx.lineTo(v.x(wx), v.y(wy));
    });
    ctx.closePath();
    if (fill) { ctx.fillStyle = fill; ctx.fill(); }
    if (stroke) { ctx.strokeStyle = stroke; ctx.lineWidth = 1; ctx.stroke(); }
}

function rectangle(x0, x1, y0, y1) { return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]; }

/** The robot at pose (x, y, theta) with wheel angles (phi1, phi2); robot: {w, r, t_w, d}. */
function robot(ctx, v, pose, wheelAngles, dims, tint) {
    const { w, r, t_w: thickness } = dims;
    const inner = Math.max(w - 0.75 * thickness, 0.5 * w);
    const rear = -Math.max(0.55 * w, 1.3 * r), front = Math.max(0.95 * w, 1.3 * r);
    const body = rectangle(rear, front, -inner, inner);
    const shadowPose = [pose[0] + 2 / v.scale, pose[1] - 2 / v.scale, pose[2]];
    polygon(ctx, v, shadowPose, body, rgb(palette.shadow));
    [[-1, wheelAngles[0]], [1, wheelAngles[1]]].forEach(([side, phi]) => {
        const y0 = side * w - 0.5 * thickness, y1 = side * w + 0.5 * thickness;
        polygon(ctx, v, pose, rectangle(-r, r, y0, y1), rgb(palette.wheel));
        for (let k = 0; k < TREAD_STRIPES; k++) {
            const angle = phi + 2 * Math.PI * k / TREAD_STRIPES, facing = Math.cos(angle);
            if (facing <= 0.05) continue;
            const bx = 0.92 * r * Math.sin(angle), inset = 0.12 * thickness;
            polygon(ctx, v, pose, [[bx, y0 + inset], [bx + 0.01, y0 + inset], [bx + 0.01, y1 - inset], [bx, y1 - inset]],
                    null, rgb(blend(palette.wheel, palette.tread, facing)));
        }
    });
    polygon(ctx, v, pose, body, rgb(tint || palette.body), rgb(palette.body_edge));
    polygon(ctx, v, pose, [[0, -w], [0.005, -w], [0.005, w], [0, w]], null, rgb(blend(palette.body, palette.body_mark, 0.35)));
    polygon(ctx, v, pose, [[front - 0.12 * w, 0], [front - 0.42 * w, 0.3 * inner], [front - 0.34 * w, 0],
                           [front - 0.42 * w, -0.3 * inner]], rgb(palette.body_mark));
    const [x, y, theta] = pose;
    ctx.fillStyle = rgb(palette.body_mark);  // Cw, and the centre of mass d ahead of it
    ctx.beginPath();
    ctx.arc(v.x(x), v.y(y), 3.5, 0, 2 * Math.PI);
    ctx.fill();
    if (dims.d) {
        ctx.strokeStyle = rgb(palette.body_mark);
        ctx.beginPath();
        ctx.arc(v.x(x + dims.d * Math.cos(theta)), v.y(y + dims.d * Math.sin(theta)), 4, 0, 2 * Math.PI);
        ctx.stroke();
    }
}

/** A time plot: series [{values, colour, label}] over times t, y range auto (symmetric). */
function plot(canvas, t, series, options) {
    const ctx = canvas.getContext("2d"), W = canvas.width, H = canvas.height;
    const left = 46, right = 8, top = 16, bottom = 18;
    ctx.fillStyle = "#fff";
    ctx.fillRect(0, 0, W, H);
    const n = t.length;
    const t0 = n ? t[0] : 0, t1 = n ? Math.max(t[n - 1], t0 + options.window) : options.window;
    let bound = options.min_range || 1e-3;
    for (const s of series) for (const value of s.values) bound = Math.max(bound, Math.abs(value));
    bound *= 1.1;
    const X = (time) => left + (time - (t1 - options.window)) / options.window * (W - left - right);
    const Y = (value) => top + (1 - (value + bound) / (2 * bound)) * (H - top - bottom);
    ctx.strokeStyle = "#e2e6ec";
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.moveTo(left, Y(0)); ctx.lineTo(W - right, Y(0));
    ctx.stroke();
    ctx.fillStyle = rgb(palette.text);
    ctx.font = "11px sans-serif";
    ctx.fillText(options.title, left, 11);
    ctx.fillText(`${(bound * options.scale).toPrecision(2)} ${options.unit}`, 2, top + 8);
    ctx.fillText(`${(-bound * options.scale).toPrecision(2)}`, 2, H - bottom);
    const first = t1 - options.window, tick = options.window > 30 ? 10 : options.window > 8 ? 5 : 1;
    ctx.strokeStyle = "#eef1f5";
    for (let time = Math.ceil(first / tick) * tick; time <= t1 + 1e-9; time += tick) {
        ctx.beginPath();
        ctx.moveTo(X(time), top); ctx.lineTo(X(time), H - bottom);
        ctx.stroke();
        ctx.fillText(`${time.toFixed(0)} s`, X(time) - 8, H - 4);
    }
    series.forEach((s, k) => {
        ctx.strokeStyle = s.colour;
        ctx.lineWidth = 1.5;
        ctx.beginPath();
        let started = false;
        for (let i = 0; i < n; i++) {
            if (t[i] < t1 - options.window) continue;
            if (!started) { ctx.moveTo(X(t[i]), Y(s.values[i])); started = true; }
            else ctx.lineTo(X(t[i]), Y(s.values[i]));
        }
        ctx.stroke();
        ctx.fillStyle = s.colour;
        ctx.fillText(s.label, left + 150 + 70 * k, 11);
    });
}

/** Digits after the point of a Python format spec such as "+.3f" (3 if none). */
function decimals(spec) {
    const match = /\.(\d+)f$/.exec(spec);
    return match ? Number(match[1]) : 3;
}

/** `value` printed as Python's format(value, spec) for the specs readouts use (a task's
 * Reading: "+.3f", ".2f"); "n/a" for a non-finite value, as the renderer prints it. */
function formatted(value, spec) {
    if (!Number.isFinite(value)) return "n/a";
    const text = value.toFixed(decimals(spec));
    return spec.startsWith("+") && value >= 0 ? `+${text}` : text;
}

diffdrive.draw = {
    view, clear, grid, shapes, trail, robot, plot, SHAPES, decimals, formatted,
    setPalette(p) { palette = Object.assign({}, palette, p); },
    get palette() { return palette; }, rgb,
};
})(typeof window !== "undefined" ? window : globalThis);
