"""Hostile input at the command-line boundary: every failure is one line on stderr naming the
key, argument or path, exit status 2, no traceback, nothing written.

Tests run as root here, and root ignores file permissions, so read-only media are emulated by
a read-only tmpfs mount when the test process may mount (else, for a normal user, by
``chmod``), by ``/sys`` (sysfs refuses new entries even to root) and by a path below a file
(``/proc/version/x``).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from pidob_design.cli import describe_failure, main
from pidob_design.design.limits import (
    MAX_FILE_BYTES,
    MAX_NESTING,
    MAX_SAMPLES,
    MAX_SEED,
    MAX_SWEEP_POINTS,
)

BIG = "1" + "0" * 400
"""An integer of 401 digits: beyond any float."""


def _run(capsys: pytest.CaptureFixture[str], *arguments: str) -> tuple[int, str, str]:
    try:
        status = main(list(arguments))
    except SystemExit as stop:  # argparse usage errors
        status = int(stop.code or 0)
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def _assert_one_line(status: int, error: str, *fragments: str) -> None:
    assert status == 2, error
    assert error.startswith("error: ") and error.count("\n") == 1, error
    assert "Traceback" not in error
    for fragment in fragments:
        assert fragment in error, (fragment, error)


def _design(folder: Path, body: str, name: str = "hostile.toml") -> Path:
    path = folder / name
    path.write_text('preset = "paper"\n' + body, encoding="utf-8")
    return path


# Design-file values: (id, file body after `preset = "paper"`, line, fragments of the error).
DESIGN_CASES = [
    ("huge-int-gain", f"[observer]\nk2 = {BIG}\n", 3, ["observer.k2", "401 digits", "1e+100"]),
    (
        "huge-int-vector-item",
        f"[vehicle]\ninertia = [0.1, {BIG}, 0.3]\n",
        3,
        ["vehicle.inertia[1]", "401 digits"],
    ),
    (
        "huge-expression-constant",
        f'[disturbance.expression]\nroll = "{BIG} * sin(t)"\n',
        3,
        ["disturbance.expression.roll", "401-digit number is too large"],
    ),
    (
        "infinite-expression-constant",
        '[disturbance.expression]\npitch = "1e999 + t"\n',
        3,
        ["disturbance.expression.pitch", "inf is beyond the limit"],
    ),
    (
        "huge-montecarlo-samples",
        f"[montecarlo]\nsamples = {BIG}\n",
        3,
        ["montecarlo.samples", f"at most {MAX_SAMPLES:,}", "401 digits"],
    ),
    (
        "montecarlo-samples-over-limit",
        f"[montecarlo]\nsamples = {MAX_SAMPLES + 1}\n",
        3,
        ["montecarlo.samples", f"at most {MAX_SAMPLES:,}"],
    ),
    (
        "seed-2-to-the-128",
        f"[simulation]\nseed = {MAX_SEED + 1}\n",
        3,
        ["simulation.seed", "at most 2^128 − 1"],
    ),
    (
        "montecarlo-seed-huge",
        f"[montecarlo]\nseed = {BIG}\n",
        3,
        ["montecarlo.seed", "2^128 − 1"],
    ),
    (
        "gyro-noise-1e200",
        "[simulation.noise]\ngyro = 1e200\n",
        3,
        ["simulation.noise.gyro", "1e+200 is beyond the limit of 1e+100"],
    ),
    (
        "ramp-1e300",
        '[[disturbance.terms]]\nkind = "ramp"\nvalue = 1e300\n',
        4,
        ["disturbance.terms[0].value", "1e+300"],
    ),
    (
        "step-1e-300",
        "[simulation]\nstep = 1e-300\n",
        3,
        ["simulation.step", "1e+301 integration steps", "2,000,000"],
    ),
    (
        "duration-1e300",
        "[simulation]\nduration = 1e300\n",
        3,
        ["simulation.duration", "1e+300"],
    ),
    (
        "duration-too-many-steps",
        "[simulation]\nduration = 1e5\nstep = 1e-3\n",
        3,
        ["simulation.duration", "1e+08 integration steps"],
    ),
    (
        "duration-too-many-auto-steps",
        "[simulation]\nduration = 1e6\n",
        3,
        ["simulation.duration", "largest automatic step of 0.05 s", "2e+07 integration steps"],
    ),
    (
        "step-not-a-number",
        '[simulation]\nstep = "fast"\n',
        3,
        ["simulation.step", 'a positive number of seconds or "auto", got "fast"'],
    ),
    (
        "step-boolean",
        "[simulation]\nstep = true\n",
        3,
        ["simulation.step", 'or "auto", got true'],
    ),
    (
        "tolerance-negative",
        "[simulation]\ntolerance = -1e-6\n",
        3,
        ["simulation.tolerance", "must be positive"],
    ),
    (
        "continuous-noise-with-auto-step",
        "[simulation.noise]\ngyro = 0.01\n",
        3,
        ["simulation.noise.gyro", "set simulation.step or simulation.sample_rate"],
    ),
    (
        "samples-times-steps",
        "[simulation]\nduration = 1000.0\nstep = 1e-3\n[montecarlo]\nsamples = 20000\n",
        6,
        ["montecarlo.samples", "sample-steps"],
    ),
    (
        "nested-arrays-100000",
        "[observer]\nk1 = " + "[" * 100_000 + "\n",
        3,
        [f"nested deeper than the limit of {MAX_NESTING} levels"],
    ),
    (
        "nested-inline-tables",
        "x = " + "{a = " * 20_000 + "1" + "}" * 20_000 + "\n",
        2,
        [f"limit of {MAX_NESTING} levels"],
    ),
    (
        "nested-array-values-closed",
        "x = " + "[" * 5000 + "]" * 5000 + "\n",
        2,
        [f"limit of {MAX_NESTING} levels"],
    ),
]


@pytest.mark.parametrize(
    ("body", "line", "fragments"),
    [case[1:] for case in DESIGN_CASES],
    ids=[case[0] for case in DESIGN_CASES],
)
def test_design_values_refused_under_their_key(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, body: str, line: int, fragments: list
) -> None:
    path = _design(tmp_path, body)
    status, output, error = _run(capsys, "validate", str(path))
    _assert_one_line(status, error, f"{path}:{line}:", *fragments)
    assert output == ""


TABLE_DEPTH_CASES = [
    ("deep-table-header", "[" + ".".join(["a"] * 100_000) + "]\nx = 1\n"),
    ("deep-dotted-key", ".".join(["a"] * 100_000) + " = 1\n"),
    ("deep-array-of-tables", "[[" + ".".join(["b"] * 5_000) + "]]\n"),
]


@pytest.mark.parametrize(
    "body", [case[1] for case in TABLE_DEPTH_CASES], ids=[case[0] for case in TABLE_DEPTH_CASES]
)
def test_deep_tables_refused_without_recursion(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, body: str
) -> None:
    path = _design(tmp_path, body)
    status, _, error = _run(capsys, "validate", str(path))
    _assert_one_line(status, error, f"{path}:2:", f"limit of {MAX_NESTING} levels")


def test_oversized_design_file_refused_before_reading(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = _design(tmp_path, "# " + "x" * MAX_FILE_BYTES + "\n")
    status, _, error = _run(capsys, "validate", str(path))
    _assert_one_line(status, error, str(path), f"larger than the limit of {MAX_FILE_BYTES:,}")


def test_integer_beyond_python_digit_limit(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = _design(tmp_path, "[observer]\nk1 = " + "9" * 5000 + "\n")
    status, _, error = _run(capsys, "validate", str(path))
    _assert_one_line(status, error, str(path), "invalid TOML")


OVERRIDE_CASES = [
    ("override-huge-int", f"observer.k1={BIG}", ["--set observer.k1", "401 digits"]),
    ("override-deep-array", "observer.k1=" + "[" * 50_000, ["--set", "observer.k1", "nested"]),
    ("override-deep-key", ".".join(["a"] * 5_000) + "=1", ["--set", f"limit of {MAX_NESTING}"]),
    ("override-huge-seed", f"simulation.seed={2**200}", ["--set simulation.seed", "2^128"]),
]


@pytest.mark.parametrize(
    ("override", "fragments"),
    [case[1:] for case in OVERRIDE_CASES],
    ids=[case[0] for case in OVERRIDE_CASES],
)
def test_overrides_refused(
    capsys: pytest.CaptureFixture[str], override: str, fragments: list
) -> None:
    status, _, error = _run(capsys, "validate", "paper", "--set", override)
    _assert_one_line(status, error, *fragments)


def test_symlink_loop_design(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    (tmp_path / "a.toml").symlink_to(tmp_path / "b.toml")
    (tmp_path / "b.toml").symlink_to(tmp_path / "a.toml")
    status, _, error = _run(capsys, "validate", str(tmp_path / "a.toml"))
    _assert_one_line(status, error, "a.toml", "Too many levels of symbolic links")


def test_300_character_design_name(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / ("d" * 300 + ".toml")
    status, _, error = _run(capsys, "validate", str(path))
    _assert_one_line(status, error, "d" * 50, "name too long")


def test_design_folder_instead_of_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    folder = tmp_path / "folder.toml"
    folder.mkdir()
    status, _, error = _run(capsys, "validate", str(folder))
    _assert_one_line(status, error, str(folder), "cannot read")


ARGUMENT_CASES = [
    (
        "sweep-points-1e9-text",
        ["sweep", "--law", "linear", "--rho", "1:2", "--points", "1e9"],
        ["--points", "expected a whole number", "'1e9'"],
    ),
    (
        "sweep-points-over-limit",
        ["sweep", "--law", "linear", "--rho", "1:2", "--points", "1000000000"],
        ["--points", f"limit of {MAX_SWEEP_POINTS:,} points"],
    ),
    (
        "montecarlo-samples-over-limit",
        ["montecarlo", "--samples", "1000000000", "--seed", "1"],
        ["--samples", f"limit of {MAX_SAMPLES:,} samples"],
    ),
    ("montecarlo-samples-zero", ["montecarlo", "--samples", "0"], ["--samples", "at least 1"]),
    (
        "montecarlo-samples-times-steps",
        [
            "montecarlo",
            "--samples",
            "20000",
            "--set",
            "simulation.duration=200",
            "--set",
            "simulation.step=1e-3",
        ],
        ["--samples", "20,000 samples × 200,000 steps", "sample-steps"],
    ),
    (
        "scheduler-not-an-address",
        ["campaign", "c.toml", "--scheduler", "notanaddress"],
        ["--scheduler", "'notanaddress' is not a scheduler address", "HOST:PORT"],
    ),
    (
        "scheduler-port-out-of-range",
        ["campaign", "c.toml", "--scheduler", "tcp://10.0.0.5:99999"],
        ["--scheduler", "is not a scheduler address"],
    ),
]


@pytest.mark.parametrize(
    ("arguments", "fragments"),
    [case[1:] for case in ARGUMENT_CASES],
    ids=[case[0] for case in ARGUMENT_CASES],
)
def test_arguments_refused(
    capsys: pytest.CaptureFixture[str], arguments: list, fragments: list
) -> None:
    status, _, error = _run(capsys, *arguments)
    _assert_one_line(status, error, *fragments)


@pytest.fixture
def read_only_folder(tmp_path: Path) -> Iterator[Path]:
    """A folder on read-only media: a read-only tmpfs (root) or a mode-555 folder (others)."""
    folder = tmp_path / "read-only"
    folder.mkdir()
    if os.geteuid() != 0:
        folder.chmod(0o555)
        yield folder
        folder.chmod(0o755)
        return
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", str(folder)],
        capture_output=True,
        check=False,
    )
    if mounted.returncode != 0:
        pytest.skip("root without mount: read-only media cannot be emulated here")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], check=True)


# Output locations: (id, setup(tmp) -> argument list, fragments). Nothing is computed first.
def _file(tmp: Path) -> Path:
    path = tmp / "existing-file"
    path.write_text("keep me\n")
    return path


def _dangling(tmp: Path) -> Path:
    link = tmp / "dangling"
    link.symlink_to(tmp / "nowhere" / "target")
    return link


def _loop(tmp: Path) -> Path:
    (tmp / "loop-a").symlink_to(tmp / "loop-b")
    (tmp / "loop-b").symlink_to(tmp / "loop-a")
    return tmp / "loop-a"


OUTPUT_CASES: list[tuple[str, Callable[[Path], list[str]], list[str]]] = [
    (
        "simulate-out-under-a-file",
        lambda tmp: ["simulate", "--out", str(_file(tmp) / "sub")],
        ["--out", "is a file, not a folder"],
    ),
    (
        "simulate-out-is-a-file",
        lambda tmp: ["simulate", "--out", str(_file(tmp))],
        ["--out", "exists and is not a folder"],
    ),
    (
        "montecarlo-out-dangling-link",
        lambda tmp: ["montecarlo", "--out", str(_dangling(tmp))],
        ["--out", "dangling symbolic link"],
    ),
    (
        "simulate-out-symlink-loop",
        lambda tmp: ["simulate", "--out", str(_loop(tmp))],
        ["--out", "Too many levels of symbolic links"],
    ),
    (
        "simulate-out-300-character-name",
        lambda tmp: ["simulate", "--out", str(tmp / ("n" * 300))],
        ["--out", "name too long"],
    ),
    (
        "simulate-out-name-without-room-for-temporary",
        lambda tmp: ["simulate", "--out", str(tmp / ("n" * 250))],
        ["--out", "a name longer than 235 bytes"],
    ),
    (
        "sweep-csv-is-a-folder",
        lambda tmp: ["sweep", "--law", "linear", "--rho", "1:2", "--csv", str(tmp)],
        ["--csv", "is a folder; give a file name"],
    ),
    (
        "sweep-csv-under-proc-file",
        lambda tmp: ["sweep", "--law", "linear", "--rho", "1:2", "--csv", "/proc/version/x.csv"],
        ["--csv", "/proc/version is a file, not a folder"],
    ),
    (
        "explore-out-in-sys",
        lambda tmp: ["explore", "--out", "/sys/pidob-explorer.html"],
        ["--out", "cannot write in /sys"],
    ),
    (
        "report-out-is-a-file",
        lambda tmp: ["report", "paper", "--out", str(_file(tmp))],
        ["--out", "exists and is not a folder"],
    ),
    (
        "compare-out-dangling",
        lambda tmp: ["compare", "paper", "paper", "--out", str(_dangling(tmp))],
        ["--out", "dangling symbolic link"],
    ),
    (
        "campaign-out-is-a-file",
        lambda tmp: ["campaign", "c.toml", "--out", str(_file(tmp))],
        ["--out", "exists and is not a folder"],
    ),
]


@pytest.mark.parametrize(
    ("setup", "fragments"),
    [case[1:] for case in OUTPUT_CASES],
    ids=[case[0] for case in OUTPUT_CASES],
)
def test_output_locations_refused_before_work(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, setup: Callable, fragments: list
) -> None:
    before = sorted(path.name for path in tmp_path.iterdir())
    arguments = setup(tmp_path)
    created = sorted(path.name for path in tmp_path.iterdir())
    status, output, error = _run(capsys, *arguments)
    _assert_one_line(status, error, *fragments)
    assert output == ""
    assert sorted(path.name for path in tmp_path.iterdir()) == created
    assert before == [] or set(before) <= set(created)


READ_ONLY_CASES = [
    ("simulate-out", lambda folder: ["simulate", "--out", str(folder / "run")]),
    ("montecarlo-out", lambda folder: ["montecarlo", "--out", str(folder / "mc" / "deep")]),
    (
        "sweep-csv",
        lambda folder: ["sweep", "--law", "linear", "--rho", "1:2", "--csv", str(folder / "s.csv")],
    ),
    ("explore-out", lambda folder: ["explore", "--out", str(folder / "page.html")]),
    ("report-out", lambda folder: ["report", "paper", "--out", str(folder)]),
    ("campaign-out", lambda folder: ["campaign", "c.toml", "--out", str(folder / "c")]),
]


@pytest.mark.parametrize(
    "arguments", [case[1] for case in READ_ONLY_CASES], ids=[case[0] for case in READ_ONLY_CASES]
)
def test_read_only_media_refused_before_work(
    capsys: pytest.CaptureFixture[str], read_only_folder: Path, arguments: Callable
) -> None:
    status, _, error = _run(capsys, *arguments(read_only_folder))
    _assert_one_line(status, error, str(read_only_folder))
    assert "read-only file system" in error or "cannot write" in error
    assert list(read_only_folder.iterdir()) == []


def test_report_folder_that_is_a_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    (tmp_path / "paper").write_text("not a folder\n")
    status, _, error = _run(capsys, "report", "paper", "--no-pdf", "--out", str(tmp_path))
    _assert_one_line(status, error, "--out", f"{tmp_path / 'paper'} exists and is not a folder")


FAILURES = [
    (
        "os-error-with-paths",
        OSError(20, "Not a directory", "/a/b", None, "/c"),
        "/a/b → /c: Not a directory",
    ),
    ("os-error-bare", PermissionError(13, "Permission denied"), "Permission denied"),
    ("recursion", RecursionError("maximum recursion depth exceeded"), "nested too deeply"),
    ("overflow", OverflowError("int too large to convert to float"), "int too large"),
    ("memory", MemoryError(), "out of memory"),
]


@pytest.mark.parametrize(
    ("error", "expected"), [case[1:] for case in FAILURES], ids=[case[0] for case in FAILURES]
)
def test_system_failures_become_one_line(error: BaseException, expected: str) -> None:
    line = describe_failure(error)
    assert expected in line and "\n" not in line


def test_failure_at_boundary_exit_2_and_debug_traceback(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from pidob_design.cli import design_commands

    def exhausted(arguments: object) -> int:
        raise MemoryError

    monkeypatch.setattr(design_commands, "validate", exhausted)
    status, _, error = _run(capsys, "validate", "paper")
    _assert_one_line(status, error, "out of memory")
    with pytest.raises(MemoryError):
        main(["--debug", "validate", "paper"])


def _interruptible() -> None:
    """Child start-up: SIGINT acts by default, as at a terminal. A suite started in the
    background of a shell ignores SIGINT, and its children would inherit that."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _interrupt_at_import(argv_setup: str) -> subprocess.CompletedProcess[str]:
    """Run a Python that starts like the ``pidob`` entry point and gets SIGINT mid-import."""
    code = (
        "import os, signal, sys\n"
        f"{argv_setup}\n"
        "import pidob_design\n"
        "os.kill(os.getpid(), signal.SIGINT)\n"
        "import pidob_design.cli\n"
        "print('not interrupted')\n"
    )
    return subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
        preexec_fn=_interruptible,
    )


@pytest.mark.parametrize(
    "argv_setup",
    [
        "sys.argv[0] = os.path.join(os.path.dirname(sys.executable), 'pidob')",
        "sys.orig_argv = [sys.executable, '-m', 'pidob_design', 'validate']",
    ],
    ids=["console-script", "python-m"],
)
def test_ctrl_c_during_start_up_is_one_line_and_130(argv_setup: str) -> None:
    finished = _interrupt_at_import(argv_setup)
    assert finished.returncode == 130
    assert finished.stderr == "error: interrupted\n"
    assert "not interrupted" not in finished.stdout


def test_library_import_keeps_default_interrupt_handler() -> None:
    finished = _interrupt_at_import("")
    assert finished.returncode != 130
    assert "KeyboardInterrupt" in finished.stderr


@pytest.mark.slow
def test_ctrl_c_during_command_is_one_line_and_130(tmp_path: Path) -> None:
    process = subprocess.Popen(
        [sys.executable, "-m", "pidob_design", "report", "paper", "--no-pdf", "--out", "out"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
        preexec_fn=_interruptible,
    )
    assert process.stderr is not None
    process.stderr.readline()  # the first progress line: the report is being computed
    process.send_signal(signal.SIGINT)
    _, error = process.communicate(timeout=300)
    assert process.returncode == 130
    assert error.strip().splitlines()[-1] == "error: interrupted"
    assert "Traceback" not in error
    out = tmp_path / "out"
    assert not out.exists() or [path.name for path in out.iterdir()] == []


@pytest.mark.slow
def test_report_for_unstable_gains_builds_and_says_so(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """k2 = −100 puts a pole in the right half plane (s² + k1 s + k2 has a root > 0): the
    runs diverge early, and the report is built, saying so in its summary."""
    path = tmp_path / "unstable.toml"
    path.write_text('preset = "paper"\nname = "unstable"\n[observer]\nk2 = -100\n')
    status, _, error = _run(
        capsys, "report", str(path), "--no-pdf", "--quiet", "--out", str(tmp_path / "out")
    )
    assert status == 0, error
    folder = tmp_path / "out" / "unstable"
    summary = json.loads((folder / "results.json").read_text())["summary"]
    stable = next(item for item in summary["other_checks"] if item["id"] == "observer_stable")
    assert stable["verdict"] == "fail" and "unstable on roll, pitch, yaw" in stable["reason"]
    diverged = next(
        item for item in summary["other_checks"] if item["id"] == "simulation_no_divergence"
    )
    assert diverged["verdict"] == "fail" and "diverged" in diverged["reason"]
    page = (folder / "index.html").read_text(encoding="utf-8")
    assert "Verdict: not acceptable as it stands" in page
    assert "the observer is unstable on roll, pitch, yaw" in page


@pytest.mark.parametrize("enabled", [True, False], ids=["collector-on", "collector-off"])
def test_loading_pauses_the_collector_only_for_a_process_command(enabled):
    """A process's command loads with the collector paused and freezes what it loaded; an
    in-process call (explicit argv) leaves the collector alone (reference: the gc module's
    own state, gc.isenabled and gc.get_freeze_count)."""
    import gc

    from pidob_design.cli import _loading_without_collection

    was = gc.isenabled()
    try:
        (gc.enable if enabled else gc.disable)()
        with _loading_without_collection(process=False):
            assert gc.isenabled() is enabled
        frozen = gc.get_freeze_count()
        with _loading_without_collection(process=True):
            assert not gc.isenabled()
            kept = [[] for _ in range(3)]  # noqa: F841 - containers, tracked while loading
        assert gc.isenabled() is enabled
        assert gc.get_freeze_count() > frozen
    finally:
        gc.unfreeze()
        (gc.enable if was else gc.disable)()
