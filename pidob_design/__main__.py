"""``python -m pidob_design`` runs the ``pidob`` command line."""

from pidob_design.cli import run

run()
