"""python -m rths.cli ...: the same as the `rths` console script."""
import sys

from . import main

sys.exit(main())
