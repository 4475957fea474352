"""``python -m pidob_design`` runs the ``pidob`` command line."""

import sys

from pidob_design.cli import main

sys.exit(main())
