import sys

from shellbuckle.cli import main

sys.exit(main())
