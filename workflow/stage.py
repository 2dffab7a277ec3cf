#!/usr/bin/python3
"""stage.py STAGE POINT_DIR --bin DIR [--threads T] [--quantity Q] [--drop-h5]: one stage of one
sweep point, as the rules of workflow/Snakefile run it (scripts/jamlines_py/stages.py)."""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "scripts"))

from jamlines_py.stages import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
