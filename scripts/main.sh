#!/usr/bin/env bash
# The main job on a fresh machine: set up, train the shipped PPO (DiffDriveLine-v1's, on the
# randomised low-cost robot) with the committed hyperparameters, then evaluate it beside
# open loop, PID and LQR: the line evaluation set, the robustness conditions (noise,
# latency, heavier robot, wider motor mismatch, 60 s) and the path task, with plots.
# After training it says whether the retrained policy is bitwise the shipped one and, if
# not, prints both policies' rows of the line evaluation (diffdrive-zoo compare).
# A killed run continues with: python scripts/train_ppo.py --resume runs/ppo
# Outputs: runs/ppo (model, VecNormalize stats, checkpoints, TensorBoard logs),
# outputs/compare, outputs/eval (line), outputs/robustness (table, plots, GIF),
# outputs/eval_path (path task), outputs/post.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
. .venv/bin/activate
export OMP_NUM_THREADS=1 MPLBACKEND=Agg SDL_VIDEODRIVER=dummy SDL_AUDIODRIVER=dummy
python scripts/train_ppo.py --env-id DiffDriveLineRandomized-v1 --out runs/ppo "$@"
diffdrive-zoo compare runs/ppo/model.zip --out outputs/compare
python scripts/evaluate.py --ppo-model runs/ppo/model.zip --out outputs/eval
python scripts/evaluate.py --task robustness --ppo-model runs/ppo/model.zip --video --out outputs/robustness
python scripts/evaluate.py --task path --out outputs/eval_path
python scripts/reproduce_post.py --out outputs/post
