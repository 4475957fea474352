"""The console entry point (pidob_design.cli.run): the exit status, every byte of output and the
exit handlers survive the prompt end of the process."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from tests.conftest import REPOSITORY, run_cli


def test_success_and_refusal_keep_their_status_and_words() -> None:
    done = run_cli("validate", "paper")
    assert (done.returncode, done.stderr) == (0, "")
    assert "is valid" in done.stdout
    refused = run_cli("validate", "no-such-design.toml")
    assert refused.returncode == 2
    assert refused.stderr == "error: no-such-design.toml: no such design file\n"


def test_long_output_arrives_whole() -> None:
    done = run_cli("analyze", "paper", "--json")
    assert done.returncode == 0
    assert json.loads(done.stdout)  # every byte, up to the closing brace


def test_exit_handlers_still_run(tmp_path: Path) -> None:
    marker = tmp_path / "handled.txt"
    script = (
        "import atexit, sys\n"
        "from pathlib import Path\n"
        f"atexit.register(lambda: Path({str(marker)!r}).write_text('handled'))\n"
        "sys.argv = ['pidob', 'validate', 'paper']\n"
        "from pidob_design.cli import run\n"
        "run()\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, cwd=REPOSITORY, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert marker.read_text(encoding="utf-8") == "handled"
