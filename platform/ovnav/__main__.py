"""``python -m ovnav`` runs the same entry point as the ``platform`` console command."""

import sys

from ovnav.cli import main

sys.exit(main())
