"""`python -m cablesim`: the command line."""

import sys

from cablesim.cli import main

sys.exit(main())
