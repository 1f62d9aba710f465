#!/usr/bin/env bash
# The main job on a fresh machine: set up, train PPO with the committed hyperparameters,
# then evaluate it beside open-loop, PID and LQR on the fixed evaluation set, with plots.
# Outputs: runs/ppo (model, VecNormalize stats, TensorBoard logs), outputs/eval (table, plots).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
. .venv/bin/activate
python scripts/train_ppo.py --out runs/ppo "$@"
python scripts/evaluate.py --ppo-model runs/ppo/model.zip --out outputs/eval
python scripts/reproduce_post.py --out outputs/post
