"""python -m shellbuckle.scenes: the `shellbuckle run` command (shellbuckle.cli.scenes)."""

import sys

from shellbuckle.cli.scenes import main

sys.exit(main())
