"""python -m shellbuckle.scenes"""

import sys

from shellbuckle.scenes import main

sys.exit(main())
