#!/usr/bin/env bash
# Create .venv (if missing) and install diffdrive-gym with everything the main job and the
# tests need. torch is pinned first: 2.13.0 is a CPU build, while an unpinned torch (or an
# unpinned stable-baselines3 in an empty venv) would pull a multi-GB CUDA build.
# pip byte-compiles every file it installs, used or not: with a warm pip cache that was most
# of the setup's time (2 of its 3 minutes here). So the packages are installed without it
# (--no-compile), and the modules the programs and the tests import are compiled once by
# importing them (Python writes their bytecode as it goes, even where
# PYTHONDONTWRITEBYTECODE is set for the rest of the job, as pip's compile would have).
# torch._dynamo is among them: torch's optimisers import it when SB3 builds or loads a
# model (2.7 s of compiling in each such process without its bytecode, 1.2 s with it).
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
compile_imports() {  # import the modules named: Python writes their bytecode
    MPLBACKEND=Agg PYGAME_HIDE_SUPPORT_PROMPT=1 env -u PYTHONDONTWRITEBYTECODE \
        python -c "import importlib, sys; [importlib.import_module(m) for m in sys.argv[1:]]" "$@"
}
compile_imports agents.ppo agents.residual_wrapper diffdrive_zoo.train_ppo torch._dynamo \
    torch.utils.tensorboard onnx onnxruntime &  # two processes: both cores
compile_imports agents.export diffdrive_gym.render diffdrive_gym.simulation.model \
    diffdrive_zoo.evaluate diffdrive_zoo.post_method diffdrive_zoo.reproduce_post \
    diffdrive_zoo.robustness imageio.v2 matplotlib.pyplot pygame pytest scipy.integrate \
    sympy.physics.mechanics
wait $!
# numba, llvmlite, gymnasium and numpy are compiled whole (about 3 s): numba imports most of
# its modules lazily, when a kernel first loads from its cache, which no import above
# reaches; without their bytecode every process compiled them again (a warm env start
# took 2.0 s instead of 1.1 s where PYTHONDONTWRITEBYTECODE is set).
site=$(python -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
env -u PYTHONDONTWRITEBYTECODE python -m compileall -q -j 0 "$site/numba" "$site/llvmlite" \
    "$site/gymnasium" "$site/numpy" > /dev/null
python -c "import torch, diffdrive_gym; print('diffdrive-gym', diffdrive_gym.__version__, '| torch', torch.__version__)"
