"""Compatibility: `python -m hillmt_mj.render`, the frog's and the pulley's pictures.

The renderer lives in `hillmt_mj.studies.frog.render`.
"""

import sys

from hillmt_mj.studies.frog.render import main

if __name__ == "__main__":
    sys.exit(main())
