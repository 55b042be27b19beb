"""python -m shellbuckle.sweep"""

import sys

from shellbuckle.sweep import main

sys.exit(main())
