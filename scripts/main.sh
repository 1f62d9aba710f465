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
# The path task (the shipped path policy) and the post's figures do not need the new
# policy: they run beside the training, sharing the two cores with it (torch takes one
# thread while the env steps and two in its gradient updates). The new policy's
# comparison, line evaluation and robustness table run side by side after it, on both
# cores. Each output is printed when everything is done, in this order.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
. .venv/bin/activate
export OMP_NUM_THREADS=1 MPLBACKEND=Agg SDL_VIDEODRIVER=dummy SDL_AUDIODRIVER=dummy
mkdir -p outputs
trap 'kill $(jobs -p) 2> /dev/null || true' EXIT  # a failed step stops the jobs beside it
python scripts/evaluate.py --task path --out outputs/eval_path > outputs/eval_path.log 2>&1 &
path_job=$!
python scripts/reproduce_post.py --out outputs/post > outputs/post.log 2>&1 &
post_job=$!
python scripts/train_ppo.py --env-id DiffDriveLineRandomized-v1 --out runs/ppo "$@"
diffdrive-zoo compare runs/ppo/model.zip --out outputs/compare > outputs/compare.log 2>&1 &
compare_job=$!
python scripts/evaluate.py --ppo-model runs/ppo/model.zip --out outputs/eval \
    > outputs/eval.log 2>&1 &
eval_job=$!
status=0
python scripts/evaluate.py --task robustness --ppo-model runs/ppo/model.zip --video \
    --out outputs/robustness > outputs/robustness.log 2>&1 || status=$?
for job in "$compare_job" "$eval_job" "$path_job" "$post_job"; do
    wait "$job" || status=$?
done
cat outputs/compare.log outputs/eval.log outputs/robustness.log outputs/eval_path.log \
    outputs/post.log
exit "$status"
