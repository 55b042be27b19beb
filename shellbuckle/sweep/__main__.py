"""python -m shellbuckle.sweep: the `sweep` command (shellbuckle.cli.sweep)."""

import sys

from shellbuckle.cli.sweep import main

sys.exit(main())
