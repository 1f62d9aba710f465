/* diffdrive.js -- the diffdrive-gym robot in the browser: simulate(), envs, episode().
 *
 * The physics and the env's step are not written here: they are registered by the
 * generated part of the page (diffdrive_gym.render.web), which holds
 *   - the model's constants(p, c) and rhs(s, v, c, out), printed by sympy's JavaScript
 *     printer from the same hoisted, cse'd expressions as the numba kernels and the C
 *     header (diffdrive_gym.simulation.codegen.model_code);
 *   - the kernel modules the package compiles with numba (the core's RK4; each env's
 *     step with its task's terms, sensors, noise generator and latency queue), translated
 *     from their generated Python text (diffdrive_gym.export.kernel_js);
 *   - each env's task settings, term weights and reference geometry.
 * This file holds what Python does around those kernels, ported line by line: the
 * arrays of one robot (engine/batch.py), reset (RobotBatch.reset_row, with numpy's
 * PCG64 and SeedSequence so a seeded reset draws what Python draws), the RK4 substep
 * rule (simulation/core.py stable_substeps, with the C header's eigenvalue solver) and
 * simulate() (simulation/simulate.py).
 *
 * API (window.diffdrive):
 *   simulate({volts: [V1, V2], duration: T, params: {K2: 0.99, d: 0.1}, hub_force: "wheel",
 *             x0: [9 numbers], dt: 0.05}) -> {t: [...], states: [[9 numbers], ...]}
 *   new diffdrive.Env(id, {hub_force, params, v_ref, action_delay, observation_noise, ...})
 *       .reset({seed, options}) -> {observation, info};  .step(action) -> {observation,
 *       reward, terminated, truncated, info}   (a goal env's observation is the Dict
 *       {observation, achieved_goal, desired_goal} of Float32Arrays, as in Python; its
 *       info has is_success; its reset options take goal: [x, y, theta])
 *   episode({env, agent, options, steps, seed, kwargs}) -> {observations, actions, rewards,
 *       terminated, truncated, infos, observation_groups}   (agents from agents.js; env
 *       default "DiffDriveLine-v1", agent "lqr", steps 400, seed 0, kwargs as gym.make's;
 *       each observation one array: a goal env's Dict concatenated as Gymnasium's
 *       FlattenObservation does: achieved_goal, desired_goal, observation, each part's
 *       [key, start, stop] in that array listed in observation_groups, null for a Box
 *       observation)
 */
(function (global) {
"use strict";

const diffdrive = global.diffdrive = global.diffdrive || {};
const registry = diffdrive.registry = diffdrive.registry || {
    layout: null, models: {}, core: {}, kernels: {}, envs: {}, instances: {},
};

/* ------------------------------------------------------------------ registration */

diffdrive.register = function (bundle) {
    if (bundle.layout) registry.layout = bundle.layout;
    Object.assign(registry.models, bundle.models || {});
    Object.assign(registry.core, bundle.core || {});
    Object.assign(registry.kernels, bundle.kernels || {});
    Object.assign(registry.envs, bundle.envs || {});
};

function layout() {
    if (!registry.layout) throw new Error("diffdrive: no model registered (load diffdrive-data.js)");
    return registry.layout;
}

function instantiate(cacheKey, factory, hubForce, modelOverride) {
    // A kernel module's functions, made once per (module, hub force, model).
    if (!registry.instances[cacheKey]) {
        const model = modelOverride || registry.models[hubForce];
        if (!model) throw new Error(`diffdrive: no model for hub_force "${hubForce}"`);
        registry.instances[cacheKey] = factory(model);
    }
    return registry.instances[cacheKey];
}

function coreKernels(hubForce) {
    return instantiate(`core/${hubForce}`, registry.core[hubForce], hubForce);
}

/* ------------------------------------------------------------------ validation */

function fail(message) { throw new RangeError(message); }

function finiteNumber(name, value) {
    if (typeof value !== "number" || !Number.isFinite(value)) {
        fail(`${name} must be a finite number, got ${JSON.stringify(value)}`);
    }
    return value;
}

function finiteVector(name, value, n) {
    if (!value || value.length !== n) fail(`${name} must be ${n} finite numbers, got ${JSON.stringify(value)}`);
    return Array.from(value, (v, k) => finiteNumber(`${name}[${k}]`, v));
}

function checkHubForce(hubForce) {
    const L = layout();
    if (hubForce in L.deprecated_hub_force_laws) {
        const name = L.deprecated_hub_force_laws[hubForce];
        console.warn(`hub_force="${hubForce}" is deprecated; use hub_force="${name}"`);
        return name;
    }
    if (!L.hub_force_laws.includes(hubForce)) {
        fail(`hub_force must be one of ${JSON.stringify(L.hub_force_laws)}, got ${JSON.stringify(hubForce)}`);
    }
    return hubForce;
}

/** RobotParams(**params) as a Float64Array in layout order (RobotParams' rules). */
function robotParams(params) {
    const L = layout();
    const given = params || {};
    const unknown = Object.keys(given).filter((k) => !L.parameter_names.includes(k));
    if (unknown.length) {
        fail(`RobotParams has no field(s) ${JSON.stringify(unknown)}; fields: ${JSON.stringify(L.parameter_names)}`);
    }
    const row = new Float64Array(L.parameter_names.length);
    L.parameter_names.forEach((name, k) => {
        const value = name in given ? given[name] : L.default_params[name];
        finiteNumber(`RobotParams.${name}`, value);
        if (!L.finite_only_params.includes(name) && !(value > 0)) {
            fail(`RobotParams.${name} must be > 0, got ${value}`);
        }
        row[k] = value;
    });
    return row;
}

function paramsObject(row) {
    const out = {};
    layout().parameter_names.forEach((name, k) => { out[name] = row[k]; });
    return out;
}

/* ------------------------------------------------------------------ numpy's generator */

const MASK64 = (1n << 64n) - 1n, MASK128 = (1n << 128n) - 1n;
const PCG_MULTIPLIER = (2549297995355413924n << 64n) + 4865540595714422341n;

function seedSequenceState(seed, nWords64) {
    // numpy.random.SeedSequence(seed).generate_state(nWords64, np.uint64)
    if (!(Number.isInteger(seed) && seed >= 0 && seed <= Number.MAX_SAFE_INTEGER)) {
        fail(`seed must be an integer in [0, 2**53), got ${JSON.stringify(seed)}`);
    }
    const INIT_A = 0x43b0d7e5, MULT_A = 0x931e8875, INIT_B = 0x8b51f9dd, MULT_B = 0x58f38ded;
    const MIX_MULT_L = 0xca01f9dd, MIX_MULT_R = 0x4973f715, XSHIFT = 16, POOL = 4;
    const entropy = [];
    let rest = BigInt(seed);
    do { entropy.push(Number(rest & 0xffffffffn)); rest >>= 32n; } while (rest > 0n);
    let hashConst = INIT_A;
    const hashmix = (value) => {
        value = (value ^ hashConst) >>> 0;
        hashConst = Math.imul(hashConst, MULT_A) >>> 0;
        value = Math.imul(value, hashConst) >>> 0;
        return (value ^ (value >>> XSHIFT)) >>> 0;
    };
    const mix = (x, y) => {
        const result = (Math.imul(MIX_MULT_L, x) - Math.imul(MIX_MULT_R, y)) >>> 0;
        return (result ^ (result >>> XSHIFT)) >>> 0;
    };
    const pool = new Array(POOL);
    for (let i = 0; i < POOL; i++) pool[i] = hashmix(i < entropy.length ? entropy[i] : 0);
    for (let src = 0; src < POOL; src++) {
        for (let dst = 0; dst < POOL; dst++) {
            if (src !== dst) pool[dst] = mix(pool[dst], hashmix(pool[src]));
        }
    }
    for (let src = POOL; src < entropy.length; src++) {
        for (let dst = 0; dst < POOL; dst++) pool[dst] = mix(pool[dst], hashmix(entropy[src]));
    }
    let hashB = INIT_B;
    const words = [];
    for (let i = 0; i < 2 * nWords64; i++) {
        let value = (pool[i % POOL] ^ hashB) >>> 0;
        hashB = Math.imul(hashB, MULT_B) >>> 0;
        value = Math.imul(value, hashB) >>> 0;
        words.push((value ^ (value >>> XSHIFT)) >>> 0);
    }
    const out = [];
    for (let i = 0; i < nWords64; i++) out.push((BigInt(words[2 * i + 1]) << 32n) | BigInt(words[2 * i]));
    return out;
}

/** numpy's Generator(PCG64(SeedSequence(seed))): the draws RobotBatch.reset_row makes. */
class NumpyGenerator {
    constructor(seed) {
        const [s0, s1, i0, i1] = seedSequenceState(seed, 4);
        const initState = (s0 << 64n) | s1, initSeq = (i0 << 64n) | i1;
        this.inc = ((initSeq << 1n) | 1n) & MASK128;
        this.state = 0n;
        this.step();
        this.state = (this.state + initState) & MASK128;
        this.step();
        this.hasUint32 = false;
        this.uinteger = 0;
    }
    step() { this.state = (this.state * PCG_MULTIPLIER + this.inc) & MASK128; }
    nextUint64() {
        this.step();
        const high = this.state >> 64n, low = this.state & MASK64;
        const x = high ^ low, rot = high >> 58n;
        return ((x >> rot) | (x << ((64n - rot) & 63n))) & MASK64;
    }
    nextUint32() {
        if (this.hasUint32) { this.hasUint32 = false; return this.uinteger; }
        const next = this.nextUint64();
        this.hasUint32 = true;
        this.uinteger = Number(next >> 32n);
        return Number(next & 0xffffffffn);
    }
    nextDouble() { return Number(this.nextUint64() >> 11n) * (1.0 / 9007199254740992.0); }
    uniform(low, high) { return low + (high - low) * this.nextDouble(); }
    /** integers(low, high) for int64 (high exclusive), Lemire's method as numpy uses it. */
    integers(low, high) {
        const range = high - 1 - low;
        if (range < 0) fail(`integers: low >= high (${low}, ${high})`);
        if (range === 0) return low;
        if (range > 0xfffffffe) fail("integers: ranges beyond 2**32 - 1 are not ported");
        const exclusive = range + 1;
        let m = BigInt(this.nextUint32()) * BigInt(exclusive);
        let leftover = Number(m & 0xffffffffn);
        if (leftover < exclusive) {
            const threshold = (0xffffffff - range) % exclusive;
            while (leftover < threshold) {
                m = BigInt(this.nextUint32()) * BigInt(exclusive);
                leftover = Number(m & 0xffffffffn);
            }
        }
        return low + Number(m >> 32n);
    }
    /** integers(0, 2**63, dtype=np.uint64): the noise generator's seed. */
    seed63() { return (this.nextUint64() * (1n << 63n)) >> 64n; }
}
diffdrive.NumpyGenerator = NumpyGenerator;

/* ------------------------------------------------------------------ RK4 substeps */

/* Eigenvalues of the n x n matrix a (1-based, destroyed): the C header's solver
 * (diffdrive_eigenvalues_ in diffdrive_model.h: Hessenberg reduction, Francis QR). */
function eigenvalues(a, n, wr, wi) {
    let nn, m, l, k, j, its, i, mmin;
    let z = 0, y, x, w, v, u, t, s, r = 0, q = 0, p = 0, anorm, swap;
    for (m = 2; m < n; m++) {
        x = 0; i = m;
        for (j = m; j <= n; j++) {
            if (Math.abs(a[j][m - 1]) > Math.abs(x)) { x = a[j][m - 1]; i = j; }
        }
        if (i !== m) {
            for (j = m - 1; j <= n; j++) { swap = a[i][j]; a[i][j] = a[m][j]; a[m][j] = swap; }
            for (j = 1; j <= n; j++) { swap = a[j][i]; a[j][i] = a[j][m]; a[j][m] = swap; }
        }
        if (x !== 0) {
            for (i = m + 1; i <= n; i++) {
                y = a[i][m - 1];
                if (y !== 0) {
                    y /= x;
                    a[i][m - 1] = y;
                    for (j = m; j <= n; j++) a[i][j] -= y * a[m][j];
                    for (j = 1; j <= n; j++) a[j][m] += y * a[j][i];
                }
            }
        }
    }
    for (i = 3; i <= n; i++) for (j = 1; j < i - 1; j++) a[i][j] = 0;
    anorm = 0;
    for (i = 1; i <= n; i++) for (j = (i > 1 ? i - 1 : 1); j <= n; j++) anorm += Math.abs(a[i][j]);
    nn = n; t = 0;
    while (nn >= 1) {
        its = 0;
        do {
            for (l = nn; l >= 2; l--) {
                s = Math.abs(a[l - 1][l - 1]) + Math.abs(a[l][l]);
                if (s === 0) s = anorm;
                if (Math.abs(a[l][l - 1]) + s === s) { a[l][l - 1] = 0; break; }
            }
            x = a[nn][nn];
            if (l === nn) {
                wr[nn] = x + t; wi[nn--] = 0;
            } else {
                y = a[nn - 1][nn - 1];
                w = a[nn][nn - 1] * a[nn - 1][nn];
                if (l === nn - 1) {
                    p = 0.5 * (y - x); q = p * p + w; z = Math.sqrt(Math.abs(q)); x += t;
                    if (q >= 0) {
                        z = p + (p >= 0 ? Math.abs(z) : -Math.abs(z));
                        wr[nn - 1] = wr[nn] = x + z;
                        if (z !== 0) wr[nn] = x - w / z;
                        wi[nn - 1] = wi[nn] = 0;
                    } else {
                        wr[nn - 1] = wr[nn] = x + p;
                        wi[nn - 1] = -(wi[nn] = z);
                    }
                    nn -= 2;
                } else {
                    if (its === 60) return -1;
                    if (its === 10 || its === 20) {
                        t += x;
                        for (i = 1; i <= nn; i++) a[i][i] -= x;
                        s = Math.abs(a[nn][nn - 1]) + Math.abs(a[nn - 1][nn - 2]);
                        y = x = 0.75 * s;
                        w = -0.4375 * s * s;
                    }
                    ++its;
                    for (m = nn - 2; m >= l; m--) {
                        z = a[m][m]; r = x - z; s = y - z;
                        p = (r * s - w) / a[m + 1][m] + a[m][m + 1];
                        q = a[m + 1][m + 1] - z - r - s;
                        r = a[m + 2][m + 1];
                        s = Math.abs(p) + Math.abs(q) + Math.abs(r);
                        p /= s; q /= s; r /= s;
                        if (m === l) break;
                        u = Math.abs(a[m][m - 1]) * (Math.abs(q) + Math.abs(r));
                        v = Math.abs(p) * (Math.abs(a[m - 1][m - 1]) + Math.abs(z) + Math.abs(a[m + 1][m + 1]));
                        if (u + v === v) break;
                    }
                    for (i = m + 2; i <= nn; i++) {
                        a[i][i - 2] = 0;
                        if (i !== m + 2) a[i][i - 3] = 0;
                    }
                    for (k = m; k <= nn - 1; k++) {
                        if (k !== m) {
                            p = a[k][k - 1]; q = a[k + 1][k - 1]; r = 0;
                            if (k !== nn - 1) r = a[k + 2][k - 1];
                            x = Math.abs(p) + Math.abs(q) + Math.abs(r);
                            if (x !== 0) { p /= x; q /= x; r /= x; }
                        }
                        s = Math.sqrt(p * p + q * q + r * r);
                        if (p < 0) s = -s;
                        if (s !== 0) {
                            if (k === m) {
                                if (l !== m) a[k][k - 1] = -a[k][k - 1];
                            } else {
                                a[k][k - 1] = -s * x;
                            }
                            p += s; x = p / s; y = q / s; z = r / s; q /= p; r /= p;
                            for (j = k; j <= nn; j++) {
                                p = a[k][j] + q * a[k + 1][j];
                                if (k !== nn - 1) { p += r * a[k + 2][j]; a[k + 2][j] -= p * z; }
                                a[k + 1][j] -= p * y;
                                a[k][j] -= p * x;
                            }
                            mmin = nn < k + 3 ? nn : k + 3;
                            for (i = l; i <= mmin; i++) {
                                p = x * a[i][k] + y * a[i][k + 1];
                                if (k !== nn - 1) { p += z * a[i][k + 2]; a[i][k + 2] -= p * r; }
                                a[i][k + 1] -= p * q;
                                a[i][k] -= p;
                            }
                        }
                    }
                }
            }
        } while (l < nn - 1);
    }
    return 0;
}

function rk4Amplification(re, im) {
    const re2 = re * re - im * im, im2 = 2 * re * im;
    const re3 = re2 * re - im2 * im, im3 = re2 * im + im2 * re;
    const re4 = re3 * re - im3 * im, im4 = re3 * im + im3 * re;
    const sr = 1 + re + re2 / 2 + re3 / 6 + re4 / 24, si = im + im2 / 2 + im3 / 6 + im4 / 24;
    return Math.sqrt(sr * sr + si * si);
}

const substepCache = new Map();

/** core.stable_substeps(rows, control_dt, v_max, hub_force): RK4 substeps per control
 * step for every parameter row (the Jacobian by the core's own rhs_jacobian kernel,
 * its dynamic block's eigenvalues, margin 2). */
function stableSubsteps(rows, controlDt, vMax, hubForce) {
    const key = JSON.stringify([rows.map((r) => Array.from(r)), controlDt, vMax, hubForce]);
    if (substepCache.has(key)) return substepCache.get(key);
    const L = layout(), K = coreKernels(hubForce), n = L.state_names.length;
    const dyn = L.dynamic_states, nd = dyn.length, margin = L.stability_margin;
    let kMin = Infinity;
    for (const p of rows) kMin = Math.min(kMin, p[L.P_K1], p[L.P_K2]);
    const top = vMax / kMin;
    const jac = K.__matrix(n, n), volts = new Float64Array(2);
    const eigRe = [], eigIm = [];
    let largest = 0;
    for (const p of rows) {
        for (let probe = 0; probe < 3; probe++) {
            const s = new Float64Array(n);
            if (probe > 0) {
                s[L.S_PHI1_DOT] = top;
                s[L.S_PHI2_DOT] = probe === 1 ? top : -top;
            }
            K.rhs_jacobian(s, volts, Float64Array.from(p), jac);
            const a = [], wr = new Float64Array(nd + 1), wi = new Float64Array(nd + 1);
            for (let i = 0; i <= nd; i++) a.push(new Float64Array(nd + 1));
            for (let i = 0; i < nd; i++) {
                for (let k = 0; k < nd; k++) {
                    a[i + 1][k + 1] = jac[dyn[i]][dyn[k]];
                    if (!Number.isFinite(a[i + 1][k + 1])) fail("params give a non-finite Jacobian; check RobotParams");
                }
            }
            if (eigenvalues(a, nd, wr, wi) !== 0) fail("the Jacobian's eigenvalues did not converge; check RobotParams");
            for (let i = 1; i <= nd; i++) {
                largest = Math.max(largest, Math.hypot(wr[i], wi[i]));
                eigRe.push(wr[i]);
                eigIm.push(wi[i]);
            }
        }
    }
    let count = Math.max(1, Math.ceil(controlDt * largest * margin / 2.83));
    for (let attempt = 0; attempt < L.max_substep_search; attempt++, count++) {
        const scale = margin * controlDt / count;
        let stable = true;
        for (let i = 0; i < eigRe.length && stable; i++) {
            const re = scale * eigRe[i], im = scale * eigIm[i];
            stable = eigRe[i] <= 0 ? rk4Amplification(re, im) <= 1 + 1e-12 : Math.hypot(re, im) <= 1;
        }
        if (stable) {
            substepCache.set(key, count);
            return count;
        }
    }
    fail("no RK4 step is stable for these params; check RobotParams");
}
diffdrive.stableSubsteps = stableSubsteps;

/* ------------------------------------------------------------------ simulate() */

/** simulate() of diffdrive_gym.simulation.simulate with dt (default the env's control
 * step, 0.05 s): the core's rk4_trajectory kernel, the same substep rule. */
diffdrive.simulate = function (spec) {
    return simulateWith(spec, {
        substeps: stableSubsteps,
        trajectory(states, volts, params, h, nSub, hubForce) {
            coreKernels(hubForce).rk4_trajectory(states, volts, params, h, nSub);
        },
    });
};

/** simulate() with another integrator (backend: substeps(rows, dt, v_max, law) and
 * trajectory(states, volts, params, h, n_sub, law)), e.g. the WebAssembly model's. */
const simulateWith = diffdrive.simulateWith = function (spec, backend) {
    const L = layout();
    const args = spec || {};
    const known = ["volts", "duration", "params", "hub_force", "x0", "dt"];
    const unknown = Object.keys(args).filter((k) => !known.includes(k));
    if (unknown.length) fail(`simulate() got unknown argument(s) ${JSON.stringify(unknown)}; arguments: ${JSON.stringify(known)}`);
    const hubForce = checkHubForce(args.hub_force === undefined ? "wheel" : args.hub_force);
    const params = robotParams(args.params);
    const duration = args.duration;
    if (!(typeof duration === "number" && Number.isFinite(duration) && duration > 0)) {
        fail(`duration must be a finite number > 0 s, got ${JSON.stringify(duration)}`);
    }
    const dt = args.dt === undefined ? L.control_dt : args.dt;
    if (!(typeof dt === "number" && Number.isFinite(dt) && dt > 0 && dt <= duration)) {
        fail(`dt must be a number in (0, duration=${duration}] s, got ${JSON.stringify(dt)}`);
    }
    const voltsAt = typeof args.volts === "function" ? args.volts
        : (() => { const v = finiteVector("volts", args.volts, 2); return () => v; })();
    const first = finiteVector("volts(0)", voltsAt(0), 2);
    const nStates = L.state_names.length;
    const x0 = args.x0 === undefined ? new Array(nStates).fill(0) : finiteVector("x0", args.x0, nStates);
    const nSteps = Math.ceil(duration / dt - 1e-9);
    const step = duration / nSteps;
    const vMax = Math.max(1, Math.abs(first[0]), Math.abs(first[1]));
    const nSub = backend.substeps([params], duration / nSteps, vMax, hubForce);
    const K = coreKernels(hubForce);
    const t = new Array(nSteps + 1);
    for (let k = 0; k <= nSteps; k++) t[k] = k * step;
    t[nSteps] = duration;  // numpy's linspace ends exactly at t_final
    const volts = K.__matrix(nSteps, 2);
    for (let k = 0; k < nSteps; k++) volts[k].set(finiteVector(`volts(${t[k]})`, voltsAt(t[k]), 2));
    const states = K.__matrix(nSteps + 1, nStates);
    states[0].set(x0);
    backend.trajectory(states, volts, params, step / nSub, nSub, hubForce);
    return {t, states: states.map((row) => Array.from(row)), state_names: L.state_names.slice(),
            substeps: nSub};
};

/* ------------------------------------------------------------------ envs */

/** How each reference places the start pose (its task's start_pose, ported; K: the
 * env's kernel module, whose named constants index the geometry row): a new reference
 * adds one entry here and, if it keeps memory of its own, one in START_MEMORY. */
const START_POSES = {
    line(K, geometry, offset, heading) {
        const lineHeading = geometry[K.LINE_HEADING];
        return [geometry[K.LINE_X] - offset * Math.sin(lineHeading),
                geometry[K.LINE_Y] + offset * Math.cos(lineHeading), lineHeading + heading];
    },
    path(K, geometry, offset, heading) {
        const at = K.PATH_HEADER;  // sample 0
        const x = geometry[at + K.PATH_X], y = geometry[at + K.PATH_Y];
        const tangent = geometry[at + K.PATH_HEADING];
        return [x - offset * Math.sin(tangent), y + offset * Math.cos(tangent), tangent + heading];
    },
};
diffdrive.START_POSES = START_POSES;

/** The reference's memory at the start (the task's start_episode, ported): where the
 * path's nearest-point search begins (its first segment, or a search of the whole path
 * for a pose given by the reset option). */
const START_MEMORY = {
    path(K, memory, options) { memory[K.MEM_REFERENCE_INDEX] = options.initial_pose ? -1 : 0; },
};

/** A tracking task's start_episode: offset and heading drawn, then the reference (one
 * the page holds), the start placed by START_POSES. Returns {geometry, pose}. */
function trackingStart(env, rng, options) {
    const task = env.task, K = env.kernels, reference = env.spec.reference;
    const offset = rng.uniform(-task.start_offset, task.start_offset);
    const heading = rng.uniform(-task.start_heading, task.start_heading);
    const geometry = env.newGeometry(options);
    const pose = START_POSES[reference](K, geometry, offset, heading);
    if (START_MEMORY[reference]) START_MEMORY[reference](K, env.memory[0], options);
    return { geometry, pose };
}

/** How each reference starts an episode (its task's start_episode, ported, drawing what
 * it draws in its order): {geometry (the row), pose (x, y, theta)}. A new reference is
 * one entry here (and one in DRAWINGS if the page does not hold its geometry). */
const START_EPISODES = {
    line: trackingStart,
    path: trackingStart,
    /** ParkingTask.start_episode: at the origin, heading uniform in +-start_heading; the
     * goal goal_distance_range away in a uniform direction with a uniform heading, or the
     * reset option "goal" (the draws are made either way). */
    goal(env, rng, options) {
        const task = env.task, K = env.kernels;
        const heading = rng.uniform(-task.start_heading, task.start_heading);
        const distance = rng.uniform(...task.goal_distance_range);
        const bearing = rng.uniform(-Math.PI, Math.PI);
        const goalHeading = rng.uniform(-Math.PI, Math.PI);
        const goal = options.goal || [distance * Math.cos(bearing), distance * Math.sin(bearing), goalHeading];
        const geometry = new Float64Array(env.spec.geometry_length);
        geometry[K.GOAL_X] = goal[0];
        geometry[K.GOAL_Y] = goal[1];
        geometry[K.GOAL_HEADING] = goal[2];
        return { geometry, pose: [0.0, 0.0, heading] };
    },
};
diffdrive.START_EPISODES = START_EPISODES;

/** The drawing of a geometry row the page does not hold (its task's shapes(), ported;
 * as diffdrive_gym.render.web.drawing_shapes writes it). */
const DRAWINGS = {
    goal(env, row) {  // ParkingTask.shapes: a PoseMarker of radius position_tolerance
        const K = env.kernels;
        return [{ shape: "pose", pose: [row[K.GOAL_X], row[K.GOAL_Y], row[K.GOAL_HEADING]],
                  radius: env.task.position_tolerance }];
    },
};
diffdrive.DRAWINGS = DRAWINGS;

function unpackRow(packed) {
    // A geometry row sent as {length, segments: [[offset, base64 float64], ...]}.
    const row = new Float64Array(packed.length);
    for (const [offset, encoded] of packed.segments) row.set(decodeFloat64(encoded), offset);
    return row;
}

function decodeBytes(encoded) {
    const text = atob(encoded);
    const bytes = new Uint8Array(text.length);
    for (let i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
    return bytes;
}
function decodeFloat64(encoded) { return new Float64Array(decodeBytes(encoded).buffer); }
function decodeFloat32(encoded) { return new Float32Array(decodeBytes(encoded).buffer); }
diffdrive.decodeFloat64 = decodeFloat64;
diffdrive.decodeFloat32 = decodeFloat32;

const ENV_KWARGS = ["hub_force", "params", "v_ref", "action_delay", "observation_noise",
    "encoder_resolution", "motor_constant_range", "motor_constant_bounds", "start_offset",
    "start_heading"];

/** The keyword arguments an env takes: hub_force, params and those of ENV_KWARGS that
 * are settings of its task (the parking task has no v_ref, start_offset). */
function envKwargs(spec) {
    return ENV_KWARGS.filter((name) => name === "hub_force" || name === "params" || name in spec.task);
}

function pair(name, value) {
    const bounds = finiteVector(name, value, 2);
    if (bounds[0] > bounds[1]) fail(`${name} must have lo <= hi, got ${JSON.stringify(value)}`);
    return bounds;
}

/** The task's settings with the page's changes (TrackingTask's rules for these fields). */
function taskSettings(spec, kwargs) {
    const task = JSON.parse(JSON.stringify(spec.task));
    if ("v_ref" in kwargs) {
        task.v_ref = finiteNumber("v_ref", kwargs.v_ref);
        if (!(task.v_ref > 0)) fail(`v_ref must be > 0, got ${task.v_ref}`);
    }
    for (const name of ["start_offset", "start_heading"]) {
        if (name in kwargs) {
            task[name] = finiteNumber(name, kwargs[name]);
            if (task[name] < 0) fail(`${name} must be >= 0, got ${task[name]}`);
        }
    }
    if (task.start_offset >= task.max_cross_track) fail(`start_offset must be < max_cross_track=${task.max_cross_track}`);
    if (task.start_heading >= task.max_heading_error) fail(`start_heading must be < max_heading_error=${task.max_heading_error}`);
    if ("action_delay" in kwargs) {
        const delay = kwargs.action_delay;
        const bounds = Array.isArray(delay) ? delay : [delay, delay];
        if (bounds.length !== 2 || !bounds.every((b) => Number.isInteger(b) && b >= 0) || bounds[0] > bounds[1]) {
            fail(`action_delay must be an int >= 0 or [lo, hi], got ${JSON.stringify(delay)}`);
        }
        task.action_delay = Array.isArray(delay) ? bounds : delay;
    }
    if ("encoder_resolution" in kwargs) {
        const ticks = kwargs.encoder_resolution;
        if (!(Number.isInteger(ticks) && ticks >= 0)) fail(`encoder_resolution must be an int >= 0, got ${ticks}`);
        task.encoder_resolution = ticks;
    }
    if ("observation_noise" in kwargs) {
        const noise = kwargs.observation_noise || {};
        const quantities = spec.noise_quantities;
        const unknown = Object.keys(noise).filter((k) => !quantities.includes(k));
        if (unknown.length) fail(`observation_noise has unknown quantities ${JSON.stringify(unknown)}; measured quantities: ${JSON.stringify(quantities)}`);
        task.observation_noise = {};
        for (const name of quantities) {
            if (name in noise) {
                const value = finiteNumber(`observation_noise["${name}"]`, noise[name]);
                if (value < 0) fail(`observation_noise["${name}"] must be >= 0, got ${value}`);
                task.observation_noise[name] = value;
            }
        }
    }
    if ("motor_constant_range" in kwargs) {
        task.motor_constant_range = pair("motor_constant_range", kwargs.motor_constant_range);
        if (!("motor_constant_bounds" in kwargs)) {
            const [lo, hi] = task.motor_constant_range;
            task.motor_constant_bounds = [Math.min(lo, 0.9), Math.max(hi, 1.1)];
        }
    }
    if ("motor_constant_bounds" in kwargs) task.motor_constant_bounds = pair("motor_constant_bounds", kwargs.motor_constant_bounds);
    const [lo, hi] = task.motor_constant_range, bounds = task.motor_constant_bounds;
    if (lo < bounds[0] || hi > bounds[1]) fail(`motor_constant_range ${JSON.stringify(task.motor_constant_range)} must lie within motor_constant_bounds ${JSON.stringify(bounds)}`);
    return task;
}

/** The task's settings_array() with the page's changes: the row the env was made with
 * (spec.settings), the entries that are task settings (a tracking task's v_ref), the
 * noise and encoder settings replaced by name (spec.setting_names). */
function settingsRow(task, spec) {
    const row = Float64Array.from(spec.settings), noise = task.observation_noise;
    const set = (name, value) => {
        const k = spec.setting_names.indexOf(name);
        if (k < 0) fail(`${spec.id} has no setting ${name}`);
        row[k] = value;
    };
    spec.setting_names.forEach((name, k) => {
        if (typeof task[name] === "number") row[k] = task[name];
    });
    set("noise_on", Object.values(noise).some((v) => v > 0) ? 1 : 0);
    set("encoder_ticks", task.encoder_resolution);
    for (const name of spec.noise_quantities) set(`noise_${name}`, noise[name] || 0);
    return row;
}

function maxDelay(task) {
    return Array.isArray(task.action_delay) ? task.action_delay[1] : task.action_delay;
}

class Env {
    /** gym.make(id, **kwargs) for the envs the page holds (kwargs: ENV_KWARGS);
     * route.model "wasm" runs the step with the WebAssembly model (the measured
     * alternative, diffdrive_gym/export/wasm.py), default the JavaScript one. */
    constructor(id, kwargs, route) {
        const spec = registry.envs[id];
        if (!spec) fail(`unknown env ${JSON.stringify(id)}; envs: ${JSON.stringify(Object.keys(registry.envs))}`);
        const args = kwargs || {};
        const allowed = envKwargs(spec);
        const unknown = Object.keys(args).filter((k) => !allowed.includes(k));
        if (unknown.length) fail(`${id} got unknown keyword(s) ${JSON.stringify(unknown)}; it takes ${JSON.stringify(allowed)}`);
        const L = layout();
        this.id = id;
        this.spec = spec;
        this.hub_force = checkHubForce(args.hub_force === undefined ? "wheel" : args.hub_force);
        this.params_nominal = robotParams(args.params);
        this.task = taskSettings(spec, args);
        const modelName = (route && route.model) || "js";
        this.kernels = instantiate(`${spec.kernels[this.hub_force]}/${this.hub_force}/${modelName}`,
                                   registry.kernels[spec.kernels[this.hub_force]], this.hub_force,
                                   modelName === "js" ? null : diffdrive.backends[modelName].model(this.hub_force));
        const K = this.kernels;
        this.observation_names = spec.observation_names;
        this.observation_groups = spec.observation_groups;
        this.reward_names = spec.reward_names;
        this.termination_reasons = spec.termination_reasons;
        this.max_episode_steps = spec.max_episode_steps;
        this.states = K.__matrix(1, L.state_names.length);
        this.actions = K.__matrix(1, 2);
        this.params = K.__matrix(1, L.parameter_names.length);
        this.params[0].set(this.params_nominal);
        this.settings = K.__matrix(1, spec.settings.length);
        this.settings[0].set(settingsRow(this.task, spec));
        this.q = K.__matrix(1, spec.q.length);
        this.q[0].set(spec.q);
        this.memory = K.__matrix(1, K.N_MEMORY + 2 * maxDelay(this.task));
        this.noise = new BigUint64Array(1);
        this.obs = K.__rows(new Float32Array(spec.observation_names.length), 1, spec.observation_names.length);
        this.reward = new Float64Array(1);
        this.reward_terms = K.__matrix(1, spec.reward_names.length);
        this.status = new Float64Array(1);
        this.quantities = K.__matrix(1, spec.n_quantities);
        this.elapsed = new Float64Array(1);
        this.active = new Uint8Array([1]);
        this.work = new Float64Array(spec.work_length + registry.models[this.hub_force].N_CONSTANTS);
        this.n_substeps = this.substeps();
        this.geometry = null;
        this.rng = null;
    }

    /** RobotBatch._substeps: the corners of motor_constant_bounds and param_ranges. */
    substeps() {
        const L = layout(), task = this.task;
        const ranges = [["K1", task.motor_constant_bounds], ["K2", task.motor_constant_bounds],
                        ...Object.entries(task.param_ranges)];
        let corners = [[]];
        for (const [, bounds] of ranges) corners = corners.flatMap((c) => bounds.map((b) => [...c, b]));
        const rows = corners.map((corner) => {
            const row = Float64Array.from(this.params_nominal);
            ranges.forEach(([name], k) => { row[L.parameter_names.indexOf(name)] = corner[k]; });
            return row;
        });
        return stableSubsteps(rows, task.control_dt, task.v_max, this.hub_force);
    }

    checkOptions(options) {
        const allowed = this.spec.reset_options;
        const given = options || {};
        const unknown = Object.keys(given).filter((k) => !allowed.includes(k));
        if (unknown.length) fail(`unknown reset option(s) ${JSON.stringify(unknown)}; allowed: ${JSON.stringify(allowed)}`);
        const checked = {};
        if ("motor_constants" in given) {
            const k = finiteVector('options["motor_constants"]', given.motor_constants, 2);
            const [lo, hi] = this.task.motor_constant_bounds;
            if (k.some((v) => v < lo || v > hi)) {
                fail(`options["motor_constants"] ${JSON.stringify(k)} lies outside the range the env was made for, motor_constant_bounds [${lo}, ${hi}]`);
            }
            checked.motor_constants = k;
        }
        if ("initial_pose" in given) checked.initial_pose = finiteVector('options["initial_pose"]', given.initial_pose, 3);
        if ("goal" in given) checked.goal = finiteVector('options["goal"]', given.goal, 3);
        if ("path" in given) {
            const paths = this.spec.geometries;
            if (!(given.path in paths)) fail(`options["path"] must name one of the page's paths ${JSON.stringify(Object.keys(paths))}, got ${JSON.stringify(given.path)}`);
            checked.path = given.path;
        }
        return checked;
    }

    /** The reference row the page holds for these options (tracking tasks). */
    newGeometry(options) {
        const geometries = this.spec.geometries;
        const name = options.path || this.spec.default_geometry;
        if (!geometries[name].row) geometries[name].row = unpackRow(geometries[name].packed);
        this.geometry_name = name;
        return geometries[name].row;
    }

    /** reset(seed, options): RobotBatch.reset_row and observe (the same draws). */
    reset(args) {
        const { seed, options } = args || {};
        const L = layout(), K = this.kernels, task = this.task;
        const checked = this.checkOptions(options);
        if (seed !== undefined && seed !== null) this.rng = new NumpyGenerator(seed);
        if (!this.rng) this.rng = new NumpyGenerator(Math.floor(Math.random() * 2 ** 32));
        const rng = this.rng;
        // RobotBatch.reset_row: the draws in its order (K, then the task's start), then
        // what the realism options draw
        const k = [rng.uniform(...task.motor_constant_range), rng.uniform(...task.motor_constant_range)];
        const memory = this.memory[0];
        memory.fill(0);
        const { geometry, pose } = START_EPISODES[this.spec.reference](this, rng, checked);
        this.geometryRows = this.geometryRows && this.geometryRows[0].length === geometry.length
            ? this.geometryRows : K.__matrix(1, geometry.length);
        this.geometryRows[0].set(geometry);
        this._drawing = this.spec.default_geometry === null  // a row the page does not hold
            ? DRAWINGS[this.spec.reference](this, this.geometryRows[0]) : null;
        let delay = task.action_delay;
        if (Array.isArray(delay)) delay = rng.integers(delay[0], delay[1] + 1);
        memory[K.MEM_DELAY] = delay;
        if (this.settings[0][K.SET_NOISE_ON] > 0) this.noise[0] = rng.seed63();
        for (const [name, [lo, hi]] of Object.entries(task.param_ranges)) {
            this.params[0][L.parameter_names.indexOf(name)] = rng.uniform(lo, hi);
        }
        const constantsK = checked.motor_constants || k;
        this.params[0][L.P_K1] = constantsK[0];
        this.params[0][L.P_K2] = constantsK[1];
        const state = this.states[0];
        state.fill(0);
        state.set(checked.initial_pose || pose, L.S_X);
        this.reward[0] = 0;
        this.reward_terms[0].fill(0);
        this.status[0] = 0;
        this.elapsed[0] = 0;
        this.kernels.step_batch(this.states, this.actions, this.params, this.settings, this.q,
                                this.geometryRows, this.n_substeps, this.memory, this.noise, this.obs,
                                this.reward, this.reward_terms, this.status, this.quantities,
                                this.elapsed, this.active, this.work, true);  // observe only
        return { observation: this.observation(), info: this.info() };
    }

    /** The observation: a copy of the step's row (float32), or for a goal env the Dict
     * of its parts, {observation, achieved_goal, desired_goal} (each a Float32Array). */
    observation() {
        const row = this.obs[0];
        if (!this.observation_groups) return Float32Array.from(row);
        const parts = {};
        for (const [key, start, stop] of this.observation_groups) parts[key] = row.slice(start, stop);
        return parts;
    }

    /** step(action): RobotBatch.step, then the time limit (gym.make's TimeLimit). */
    step(action) {
        if (!this.geometryRows) fail("call reset() before step()");
        const a = finiteVector("action", action, 2);
        this.actions[0][0] = a[0];
        this.actions[0][1] = a[1];
        this.kernels.step_batch(this.states, this.actions, this.params, this.settings, this.q,
                                this.geometryRows, this.n_substeps, this.memory, this.noise, this.obs,
                                this.reward, this.reward_terms, this.status, this.quantities,
                                this.elapsed, this.active, this.work, false);
        return {
            observation: this.observation(), reward: this.reward[0],
            terminated: this.status[0] !== 0,
            truncated: this.elapsed[0] >= this.max_episode_steps,
            info: this.info(),
        };
    }

    info() {
        const L = layout(), q = this.quantities[0], s = this.states[0];
        const info = { pose: [s[L.S_X], s[L.S_Y], s[L.S_THETA]] };
        for (const [key, k] of this.spec.info_quantities) info[key] = q[k];
        info.motor_constants = [this.params[0][L.P_K1], this.params[0][L.P_K2]];
        info.termination_reason = this.status[0];
        if (this.spec.success_codes.length) info.is_success = this.spec.success_codes.includes(this.status[0]);
        this.reward_names.forEach((name, k) => { info[`reward_${name}`] = this.reward_terms[0][k]; });
        return info;
    }

    /** The full state (9), the wheel angles and the current geometry's drawing. */
    get state() { return this.states[0]; }
    get time() { return this.elapsed[0] * this.task.control_dt; }
    get drawing() { return this._drawing || this.spec.geometries[this.geometry_name].drawing; }
}
diffdrive.Env = Env;
diffdrive.envIds = () => Object.keys(registry.envs);

/* ------------------------------------------------------------------ episode() */

/** An observation as one array: as is, or a goal env's Dict concatenated in its keys'
 * order (env.observation_groups: Gymnasium's sorted keys, achieved_goal, desired_goal,
 * observation), which is what gymnasium.wrappers.FlattenObservation gives. */
function flatten(env, observation) {
    if (!env.observation_groups) return Array.from(observation);
    return env.observation_groups.flatMap(([key]) => Array.from(observation[key]));
}
diffdrive.flattenObservation = flatten;

/** [key, start, stop] of each part in the flattened observation (null for a Box). */
function flatGroups(env) {
    if (!env.observation_groups) return null;
    let at = 0;
    return env.observation_groups.map(([key, start, stop]) => [key, at, (at += stop - start)]);
}

/** One episode of an agent (agents.js) on an env, as the Python loop runs it:
 *   obs, info = env.reset(seed=seed, options=options); agent.reset()
 *   for each step: action = agent.act(obs); obs, reward, ... = env.step(action)
 * until `steps` steps, termination or the time limit. */
diffdrive.episode = function (spec) {
    const args = spec || {};
    const known = ["env", "agent", "options", "steps", "seed", "kwargs"];
    const unknown = Object.keys(args).filter((k) => !known.includes(k));
    if (unknown.length) fail(`episode() got unknown argument(s) ${JSON.stringify(unknown)}; arguments: ${JSON.stringify(known)}`);
    const steps = args.steps === undefined ? 400 : args.steps;
    if (!(Number.isInteger(steps) && steps >= 0)) fail(`steps must be an integer >= 0, got ${JSON.stringify(steps)}`);
    const env = new Env(args.env === undefined ? "DiffDriveLine-v1" : args.env, args.kwargs);
    const agent = diffdrive.makeAgent(args.agent === undefined ? "lqr" : args.agent, env);
    const first = env.reset({ seed: args.seed === undefined ? 0 : args.seed, options: args.options });
    agent.reset();
    let observation = first.observation;
    const out = { observations: [flatten(env, observation)], actions: [], rewards: [],
                  infos: [first.info], terminated: false, truncated: false,
                  observation_groups: flatGroups(env) };
    for (let k = 0; k < steps; k++) {
        const action = agent.act(observation);
        const result = env.step(action);
        out.actions.push(Array.from(action));
        out.rewards.push(result.reward);
        out.observations.push(flatten(env, result.observation));
        out.infos.push(result.info);
        observation = result.observation;
        if (result.terminated || result.truncated) {
            out.terminated = result.terminated;
            out.truncated = result.truncated;
            break;
        }
    }
    return out;
};

})(typeof window !== "undefined" ? window : globalThis);
