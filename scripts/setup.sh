#!/usr/bin/env bash
# Create .venv (if missing) and install diffdrive-gym with everything the main job and the
# tests need. torch is pinned first: 2.13.0 is a CPU build, while an unpinned torch (or an
# unpinned stable-baselines3 in an empty venv) would pull a multi-GB CUDA build.
# pip byte-compiles every file it installs, used or not: with a warm pip cache that was most
# of the setup's time (2 of its 3 minutes here). So the packages are installed without it
# (--no-compile), and the modules the programs and the tests import are compiled once by
# importing them (Python writes their bytecode as it goes, even where
# PYTHONDONTWRITEBYTECODE is set for the rest of the job, as pip's compile would have).
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    "$PYTHON" -m venv .venv
fi
. .venv/bin/activate
python -m pip install --quiet --upgrade pip "setuptools>=77" wheel
python -m pip install --quiet --no-compile "torch==2.13.0"
python -m pip install --quiet --no-compile -e ".[train,render,dev,export]"
MPLBACKEND=Agg PYGAME_HIDE_SUPPORT_PROMPT=1 env -u PYTHONDONTWRITEBYTECODE python -c "
import agents.export, agents.ppo, agents.residual_wrapper, diffdrive_gym.integrations.sb3
import diffdrive_gym.render, diffdrive_gym.simulation.model
import diffdrive_zoo.evaluate, diffdrive_zoo.post_method, diffdrive_zoo.reproduce_post
import diffdrive_zoo.robustness, diffdrive_zoo.train_ppo
import imageio.v2, matplotlib.pyplot, numba, onnx, onnxruntime, pygame, pytest, scipy.integrate
import scipy.linalg, stable_baselines3, sympy.physics.mechanics, torch.utils.tensorboard
"
python -c "import torch, diffdrive_gym; print('diffdrive-gym', diffdrive_gym.__version__, '| torch', torch.__version__)"
