"""A PPO policy's deterministic actor compiled with numba: one call for a batch of inputs.

:class:`CompiledActor` evaluates :class:`agents.export.policy_weights.PolicyWeights` (the
observation normalisation, the MLP and the action clip) row by row in float32, each
output summed in input order from its bias, exactly as the exported C
(``diffdrive_ppo_act``) does: the same actions bit for bit (``tests/test_export.py``). A
row's action does not depend on the batch it is in (no BLAS, whose summation order
changes with the batch size). SB3's ``predict`` runs the same network through torch,
whose matrix products sum in another order, so the two agree to float32 rounding (at most
2.1e-7 on the shipped line policy's inputs, ``tests/test_agents_batch.py``), and the
compiled actor costs microseconds per call where ``predict`` costs hundreds.
"""

from __future__ import annotations

import numba
import numpy as np

from agents.export.policy_weights import PolicyWeights

ACTIVATION_CODES: dict[str, int] = {"identity": 0, "tanh": 1, "relu": 2, "elu": 3,
                                    "leaky_relu": 4}
"""The kernel's code of each layer activation (``policy_weights.ACTIVATIONS`` and the
action layer's identity)."""

@numba.njit(cache=True, nogil=True, error_model="numpy")
def actor_rows(inputs, mean, scale, clip, normalize, weights, biases, shapes, codes, alphas,
               squash, out):
    """Write the actions of every row of ``inputs`` into ``out`` (see the module docstring;
    the layers' transposed weights, biases, (n_out, n_in) shapes, activation codes and
    alphas concatenated, first layer first). Compiled on first call (numba's cache)."""
    width = max(inputs.shape[1], np.max(shapes))
    x = np.empty(width, dtype=np.float32)
    y = np.empty(width, dtype=np.float32)
    zero = np.float32(0.0)
    for row in range(inputs.shape[0]):
        for i in range(inputs.shape[1]):
            if normalize:
                o = (np.float64(inputs[row, i]) - mean[i]) * scale[i]
                o = min(max(o, -clip), clip)
                x[i] = np.float32(o)
            else:
                x[i] = inputs[row, i]
        w_at = 0
        b_at = 0
        n_out = 0
        for layer in range(codes.shape[0]):
            n_out, n_in = shapes[layer, 0], shapes[layer, 1]
            for i in range(n_out):
                y[i] = biases[b_at + i]
            for j in range(n_in):
                xj = x[j]
                for i in range(n_out):
                    y[i] += weights[w_at + j * n_out + i] * xj
            w_at += n_out * n_in
            b_at += n_out
            code, alpha = codes[layer], alphas[layer]
            for i in range(n_out):
                v = y[i]
                if code == 1:
                    v = np.tanh(v)
                elif code == 2:
                    v = v if v > zero else zero
                elif code == 3:
                    v = v if v > zero else alpha * np.expm1(v)
                elif code == 4:
                    v = v if v >= zero else alpha * v
                x[i] = v
        for i in range(n_out):
            a = np.tanh(x[i]) if squash else x[i]
            out[row, i] = min(max(a, np.float32(-1.0)), np.float32(1.0))


class CompiledActor:
    """``actor(inputs)``: float32 (n, n_obs) policy inputs -> float32 (n, n_actions) in
    [-1, 1], the deterministic action of ``weights``."""

    def __init__(self, weights: PolicyWeights) -> None:
        layers = (*weights.hidden, weights.action)
        self.weights = weights
        self._mean = np.ascontiguousarray(weights.obs_mean, dtype=np.float64)
        self._scale = np.ascontiguousarray(weights.obs_scale, dtype=np.float64)
        self._clip = float(weights.obs_clip)
        self._normalize = bool(weights.normalize)
        self._weights = np.concatenate(  # each layer transposed, [in][out], as in the C
            [np.ascontiguousarray(layer.weight.T, dtype=np.float32).ravel()
             for layer in layers])
        self._biases = np.concatenate([layer.bias.astype(np.float32) for layer in layers])
        self._shapes = np.array([layer.weight.shape for layer in layers], dtype=np.int64)
        self._codes = np.array([ACTIVATION_CODES[layer.activation] for layer in layers],
                               dtype=np.int64)
        self._alphas = np.array([layer.alpha for layer in layers], dtype=np.float32)
        self._squash = bool(weights.squash)

    def __call__(self, inputs: np.ndarray) -> np.ndarray:
        inputs = np.ascontiguousarray(inputs, dtype=np.float32)
        if inputs.ndim != 2 or inputs.shape[1] != self.weights.n_obs:
            raise ValueError(f"inputs must have shape (n, {self.weights.n_obs}), got "
                             f"{inputs.shape}")
        out = np.empty((len(inputs), self.weights.n_actions), dtype=np.float32)
        actor_rows(inputs, self._mean, self._scale, self._clip, self._normalize,
                     self._weights, self._biases, self._shapes, self._codes, self._alphas,
                     self._squash, out)
        return out
