"""Benchmarks of diffdrive-gym, each figure printed beside a baseline measured in the same run.

The sections are the :mod:`benchmarks` package of the repository (``python
scripts/benchmark.py --list``); this file is their entry point::

    python scripts/benchmark.py [--quick] [--only drift --only batch] [--json out.json]
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # the repo's benchmarks/

from benchmarks import harness  # noqa: E402 - after the path: registers every section

SECTIONS, Report, main, selected_sections = (harness.SECTIONS, harness.Report, harness.main,
                                             harness.selected_sections)

if __name__ == "__main__":
    sys.exit(main())
