#!/usr/bin/env bash
# Create .venv (if missing) and install diffdrive-gym with everything the main job and the
# tests need. torch is pinned first: 2.13.0 is a CPU build, while an unpinned torch (or an
# unpinned stable-baselines3 in an empty venv) would pull a multi-GB CUDA build.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    "$PYTHON" -m venv .venv
fi
. .venv/bin/activate
python -m pip install --quiet --upgrade pip "setuptools>=77" wheel
python -m pip install --quiet "torch==2.13.0"
python -m pip install --quiet -e ".[train,render,dev,export]"
python -c "import torch, diffdrive_gym; print('diffdrive-gym', diffdrive_gym.__version__, '| torch', torch.__version__)"
