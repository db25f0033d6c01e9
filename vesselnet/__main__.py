"""python -m vesselnet: the command line (vesselnet/app/cli.py)."""
import sys

from .app.cli import main

sys.exit(main())
