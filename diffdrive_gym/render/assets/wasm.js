/* wasm.js -- the WebAssembly model as a backend of diffdrive.js (diffdrive_gym/export/wasm.py).
 *
 * diffdrive.wasmModules[law] holds each compiled model (base64, registered before this
 * file); backends.wasm.simulate(spec) is simulate() with diffdrive_rk4 per sample and
 * diffdrive_stable_substeps; backends.wasm.model(law) the {constants, rhs} an env's
 * translated step takes instead of the JavaScript model. */
(function (diffdrive) {
"use strict";
const instances = {};
function instance(law) {
    if (!instances[law]) {
        const text = atob(diffdrive.wasmModules[law]);
        const bytes = new Uint8Array(text.length);
        for (let i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
        const exports = new WebAssembly.Instance(new WebAssembly.Module(bytes), {}).exports;
        const heap = new Float64Array(exports.memory.buffer);
        const base = exports.diffdrive_wasm_buffer() / 8;
        // Regions of the scratch buffer (doubles): params, c, state, volts, out.
        const at = { p: base, c: base + 16, s: base + 64, v: base + 80, out: base + 96, rows: base + 128 };
        instances[law] = { exports, heap, at };
    }
    return instances[law];
}

function model(law) {
    const w = instance(law), heap = w.heap, at = w.at, e = w.exports;
    const nC = diffdrive.registry.models[law].N_CONSTANTS;
    return {
        N_CONSTANTS: nC, hub_force: law,
        constants(p, c) {
            heap.set(p, at.p);
            e.diffdrive_constants(at.p * 8, at.c * 8);
            c.set(heap.subarray(at.c, at.c + nC));
        },
        rhs(s, v, c, out) {
            heap.set(s, at.s);
            heap[at.v] = v[0];
            heap[at.v + 1] = v[1];
            heap.set(c, at.c);
            e.diffdrive_rhs_c(at.s * 8, at.v * 8, at.c * 8, at.out * 8);
            out.set(heap.subarray(at.out, at.out + s.length));
        },
    };
}

/** simulate() with diffdrive_rk4 per sample and diffdrive_stable_substeps. */
function simulate(spec) {
    return diffdrive.simulateWith(spec, {
        substeps(rows, controlDt, vMax, law) {
            const w = instance(law);
            rows.forEach((row, k) => w.heap.set(row, w.at.rows + k * row.length));
            const n = w.exports.diffdrive_stable_substeps(w.at.rows * 8, rows.length, controlDt, vMax);
            if (n < 0) throw new RangeError("diffdrive_stable_substeps failed for these params");
            return n;
        },
        trajectory(states, volts, params, h, nSub, law) {
            const w = instance(law), heap = w.heap, at = w.at, e = w.exports;
            heap.set(params, at.p);
            heap.set(states[0], at.s);
            for (let k = 0; k < volts.length; k++) {
                heap[at.v] = volts[k][0];
                heap[at.v + 1] = volts[k][1];
                e.diffdrive_rk4(at.s * 8, at.v * 8, at.p * 8, h, nSub);
                states[k + 1].set(heap.subarray(at.s, at.s + states[k + 1].length));
            }
        },
    });
}

diffdrive.backends = diffdrive.backends || {};
diffdrive.backends.wasm = { simulate, model, instance };
})(window.diffdrive);
