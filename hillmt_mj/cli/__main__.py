"""`python -m hillmt_mj.cli`: the console script."""

import sys

from hillmt_mj.cli import main

sys.exit(main())
