"""python -m shellbuckle.bench [rg|sweep|shell3d] (the command `shellbuckle bench`)"""

import sys

from shellbuckle.cli import main

sys.exit(main(["bench", *sys.argv[1:]]))
