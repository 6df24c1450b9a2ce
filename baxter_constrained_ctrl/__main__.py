"""``python -m baxter_constrained_ctrl`` runs ``baxter_ctrl``."""

import sys

from .cli import main

sys.exit(main())
