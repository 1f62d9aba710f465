"""The PPO actor as an ONNX model, ``ppo_policy.onnx``.

The graph is built node by node with ``onnx.helper`` from
:class:`agents.export.policy_weights.PolicyWeights` (no torch exporter, no onnxscript): it is the
deterministic actor with the observation normalisation and the action clip folded in,

    obs float32 (batch, n_obs) [, base_action (batch, 2)] [, older_actions (batch, 2 L)]
      -> Concat
      -> Cast double -> Sub mean -> Mul scale -> Clip +-clip_obs -> Cast float   (VecNormalize)
      -> [Gemm W_k, b_k -> activation] per hidden layer                          (float32)
      -> Gemm W_a, b_a [-> Tanh if squashed] -> Clip [-1, 1]
      [-> Mul scale -> Add base_action -> Clip [-1, 1]]                (residual policy)
      -> action float32 (batch, 2)

exactly the arithmetic of :class:`agents.ppo.PPOAgent` (normalisation in double, like its
numpy code). A policy trained with a command history of length L
(:mod:`diffdrive_gym.integrations.command_history`) has a second input, ``older_actions``:
the caller's last L commands before the previous one, newest first, (motor 1, motor 2) each,
zeros at
an episode's start. A policy that corrects the LQR (:mod:`agents.residual`) takes the
LQR's command for the same observation as ``base_action``: the caller runs the LQR
(``diffdrive_lqr_act`` of the exported C header, or ``agents.lqr.LQRAgent``) with its
integrators, as it keeps the older actions (the network's own outputs, for a residual
policy). ``onnx.checker.check_model(full_check=True)`` validates opset and shapes.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from agents.export.policy_weights import PolicyWeights

if TYPE_CHECKING:
    import onnx

OPSET = 17
"""ONNX opset of the exported graph (onnxruntime >= 1.13 runs it)."""
INPUT_NAME = "obs"
HISTORY_INPUT_NAME = "older_actions"
BASE_INPUT_NAME = "base_action"
OUTPUT_NAME = "action"


def input_feed(policy: PolicyWeights, inputs: np.ndarray) -> dict[str, np.ndarray]:
    """The model's named inputs from rows of the network's input (batch, n_obs): the
    observation, then the LQR's command (a residual policy), then the older actions."""
    inputs = np.asarray(inputs, dtype=np.float32)
    bounds = {INPUT_NAME: (0, policy.n_env_obs),
              BASE_INPUT_NAME: (policy.n_env_obs, policy.n_env_obs + policy.n_base),
              HISTORY_INPUT_NAME: (policy.n_env_obs + policy.n_base, policy.n_obs)}
    return {name: np.ascontiguousarray(inputs[:, lo:hi])
            for name, (lo, hi) in bounds.items() if hi > lo}


def policy_onnx(policy: PolicyWeights) -> onnx.ModelProto:
    """The ONNX ``ModelProto`` of the actor: input ``obs`` float32 (batch, n_env_obs)
    (``base_action`` float32 (batch, 2) for a residual policy, ``older_actions`` float32
    (batch, 2 L) for a command history of length L), output ``action`` float32 (batch,
    n_actions); checked with ``onnx.checker``."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    nodes, initializers = [], []

    def constant(name: str, array: np.ndarray) -> str:
        initializers.append(numpy_helper.from_array(np.asarray(array), name))
        return name

    x = INPUT_NAME
    inputs = [helper.make_tensor_value_info(INPUT_NAME, TensorProto.FLOAT,
                                            ["batch", policy.n_env_obs])]
    if policy.residual_scale:
        inputs.append(helper.make_tensor_value_info(
            BASE_INPUT_NAME, TensorProto.FLOAT, ["batch", policy.n_base]))
    if policy.command_history:
        inputs.append(helper.make_tensor_value_info(
            HISTORY_INPUT_NAME, TensorProto.FLOAT, ["batch", 2 * policy.command_history]))
    if len(inputs) > 1:
        nodes.append(helper.make_node("Concat", [value.name for value in inputs],
                                      ["policy_input"], axis=1))
        x = "policy_input"
    if policy.normalize:
        mean = constant("obs_mean", policy.obs_mean.astype(np.float64))
        scale = constant("obs_scale", policy.obs_scale.astype(np.float64))
        low = constant("obs_clip_low", np.array(-policy.obs_clip, dtype=np.float64))
        high = constant("obs_clip_high", np.array(policy.obs_clip, dtype=np.float64))
        nodes += [
            helper.make_node("Cast", [x], ["obs_double"], to=TensorProto.DOUBLE),
            helper.make_node("Sub", ["obs_double", mean], ["obs_centred"]),
            helper.make_node("Mul", ["obs_centred", scale], ["obs_scaled"]),
            helper.make_node("Clip", ["obs_scaled", low, high], ["obs_clipped"]),
            helper.make_node("Cast", ["obs_clipped"], ["obs_normalized"], to=TensorProto.FLOAT),
        ]
        x = "obs_normalized"
    layers = [*policy.hidden, policy.action]
    for k, layer in enumerate(layers):
        w = constant(f"w{k}", layer.weight.astype(np.float32))
        b = constant(f"b{k}", layer.bias.astype(np.float32))
        nodes.append(helper.make_node("Gemm", [x, w, b], [f"linear{k}"], transB=1))
        x = f"linear{k}"
        if layer.activation == "identity":
            continue
        op, attributes = {"tanh": ("Tanh", {}), "relu": ("Relu", {}),
                          "elu": ("Elu", {"alpha": layer.alpha}),
                          "leaky_relu": ("LeakyRelu", {"alpha": layer.alpha})}[layer.activation]
        nodes.append(helper.make_node(op, [x], [f"hidden{k}"], **attributes))
        x = f"hidden{k}"
    if policy.squash:
        nodes.append(helper.make_node("Tanh", [x], ["squashed"]))
        x = "squashed"
    low = constant("action_low", np.array(-1.0, dtype=np.float32))
    high = constant("action_high", np.array(1.0, dtype=np.float32))
    if policy.residual_scale:  # action = clip(base + scale * clip(network), -1, 1)
        scale = constant("residual_scale", np.array(policy.residual_scale, dtype=np.float32))
        nodes += [helper.make_node("Clip", [x, low, high], ["residual"]),
                  helper.make_node("Mul", ["residual", scale], ["residual_scaled"]),
                  helper.make_node("Add", [BASE_INPUT_NAME, "residual_scaled"], ["composed"])]
        x = "composed"
    nodes.append(helper.make_node("Clip", [x, low, high], [OUTPUT_NAME]))

    graph = helper.make_graph(
        nodes, "ppo_actor",
        inputs,
        [helper.make_tensor_value_info(OUTPUT_NAME, TensorProto.FLOAT,
                                       ["batch", policy.n_actions])],
        initializers,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)],
                              producer_name="diffdrive-gym")
    model.ir_version = 8  # the IR of opset 17; older runtimes read it
    model.doc_string = (f"Deterministic PPO actor from {Path(policy.source).name} with "
                        "VecNormalize observation normalisation and the action clip folded in.")
    onnx.checker.check_model(model, full_check=True)
    return model

