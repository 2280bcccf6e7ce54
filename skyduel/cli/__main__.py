"""``python -m skyduel.cli``: the same as the ``skyduel`` console script."""

import sys

from skyduel.cli import main

sys.exit(main())
