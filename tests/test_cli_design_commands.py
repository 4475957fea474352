"""``pidob validate``, ``pidob show`` and the command line's handling of bad input."""

from __future__ import annotations

import json
import tomllib

import pytest

from pidob_design.cli import main
from tests.conftest import run_cli


def test_version_and_help():
    result = run_cli("--version")
    assert result.returncode == 0
    assert result.stdout.startswith("pidob ")
    for command in ("validate", "show"):
        result = run_cli(command, "--help")
        assert result.returncode == 0, command
        assert "--set" in result.stdout


def test_show_paper_json_prints_the_papers_parameters():
    result = run_cli("show", "paper", "--json")
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    # Paper section IV.C and Table I (docs/theory.md §13).
    assert data["vehicle"]["inertia"] == [0.177, 0.177, 0.334]
    assert data["observer"] == {"k1": [10.0, 10.0, 10.0], "k2": [100.0, 100.0, 100.0]}
    assert data["controller"]["alpha"] == [5.0, 8.0, 5.0, 8.0, 4.0, 6.0]
    assert data["simulation"]["initial_attitude"] == [0.5, 0.5, 0.0]
    assert data["disturbance"]["model"] == "paper"


def test_show_toml_applies_overrides_and_round_trips(tmp_path):
    result = run_cli("show", "paper", "--set", "observer.k1=20", "--set", "name=trial")
    assert result.returncode == 0, result.stderr
    data = tomllib.loads(result.stdout)
    assert data["observer"]["k1"] == [20.0, 20.0, 20.0]
    assert data["name"] == "trial"
    path = tmp_path / "trial.toml"
    path.write_text(result.stdout)
    assert run_cli("validate", str(path)).returncode == 0


def test_validate_ok():
    result = run_cli("validate", "analysis/high-gain.toml")
    assert result.returncode == 0
    assert "is valid" in result.stdout


@pytest.mark.parametrize(
    ("arguments", "expected"),
    [
        (["validate", "missing.toml"], "error: missing.toml: no such design file"),
        (
            ["validate", "paper", "--set", "observer.k1=ten"],
            'error: --set observer.k1: observer.k1: expected a number, got "ten"',
        ),
        (["show", "paper", "--set", "observer"], "error: --set observer: expected dotted.key"),
        (["validate"], "error: pidob validate: the following arguments are required: DESIGN"),
        (["frobnicate"], "error: pidob: argument COMMAND: invalid choice: 'frobnicate'"),
    ],
    ids=["missing-file", "bad-set-value", "bad-set-syntax", "missing-argument", "bad-command"],
)
def test_bad_input_is_one_line_exit_two(arguments, expected):
    result = run_cli(*arguments)
    assert result.returncode == 2
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(expected), lines[0]
    assert "Traceback" not in result.stderr


def test_bad_file_names_file_line_and_key(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text('preset = "paper"\n[observer]\nk1 = "ten"\n')
    result = run_cli("validate", str(path))
    assert result.returncode == 2
    assert result.stderr.strip() == f'error: {path}:3: observer.k1: expected a number, got "ten"'


def test_debug_shows_the_traceback():
    result = run_cli("--debug", "validate", "missing.toml")
    assert result.returncode != 0
    assert "Traceback" in result.stderr
    assert "DesignError" in result.stderr


def test_every_command_has_help():
    from pidob_design.cli import COMMANDS, build_parser

    parser = build_parser()
    subparsers = next(action for action in parser._actions if action.dest == "command")
    assert set(subparsers.choices) == set(COMMANDS)
    for name, command in subparsers.choices.items():
        text = command.format_help()
        assert text.startswith(f"usage: pidob {name}"), name
        assert command.get_default("handler") is not None, name


def test_validate_warns_about_unstable_gains_and_exits_0(capsys):
    assert main(["validate", "paper", "--set", "observer.k2=[100, -5, 100]"]) == 0
    captured = capsys.readouterr()
    assert "is valid (1 stability warning)" in captured.out
    assert captured.err.startswith("warning: observer.k2: pitch observer error dynamics unstable")
    assert (
        main(["validate", "paper", "--json", "--set", "controller.alpha=[5, 4, 5, 8, 4, 6]"]) == 0
    )
    data = json.loads(capsys.readouterr().out)
    assert data["valid"] is True and len(data["warnings"]) == 1
    assert data["warnings"][0].startswith("controller.alpha: roll backstepping")
    assert main(["validate", "paper", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["warnings"] == []


def test_validate_lists_several_errors_and_exits_2(capsys, tmp_path):
    path = tmp_path / "typos.toml"
    path.write_text(
        'name = "typos"\npreset = "paper"\n[observer]\nk1 = "ten"\n[simulation]\nduraton = 1\n',
        encoding="utf-8",
    )
    assert main(["validate", str(path)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert lines == [
        f'error: {path}:4: observer.k1: expected a number, got "ten"',
        f"error: {path}:6: simulation.duraton: unknown key; did you mean 'duration'?",
    ]
