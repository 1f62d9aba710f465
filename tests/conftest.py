"""Shared test setup: make the test helpers (``post_reference``) importable.

Works whether pytest imports test modules as top-level modules (rootdir-relative,
``prepend`` mode) or as ``tests.*`` (``python -m pytest`` from the repository root).
"""

import sys
from pathlib import Path

TESTS_DIR = Path(__file__).resolve().parent
REPO_ROOT = TESTS_DIR.parent
for path in (str(TESTS_DIR), str(REPO_ROOT)):
    if path not in sys.path:
        sys.path.insert(0, path)
