"""`python -m shellbuckle`: the command line (shellbuckle.cli.main)."""

import sys

from shellbuckle.cli import main

sys.exit(main())
