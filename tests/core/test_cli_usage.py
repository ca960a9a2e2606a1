"""Command-line conventions shared by `reentry-gms` and `reentry-advisory` (cli_dispatch)."""

from __future__ import annotations

import pytest

from reentry_gms.cli import main


def _error(capsys, argv: list[str]) -> str:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    return capsys.readouterr().err


def test_no_abbreviated_options(capsys, tmp_path):
    err = _error(capsys, ["analyze", "x.csv", "--ou", str(tmp_path)])
    assert "unrecognized arguments: --ou" in err


def test_unknown_option_reported_before_a_missing_required_one(capsys):
    err = _error(capsys, ["analyze", "--rtf", "5", "x.csv"])
    assert "unrecognized arguments: --rtf" in err
    assert "required" not in err


def test_a_subcommand_error_shows_its_own_usage(capsys):
    err = _error(capsys, ["trajectory", "check", "--bogus", "x.csv"])
    assert err.startswith("usage: reentry-gms trajectory check")
    assert "reentry-gms trajectory check: error: unrecognized arguments: --bogus" in err


def test_missing_required_and_bad_command_unchanged(capsys):
    assert "required: trajectory, --out" in _error(capsys, ["analyze"])
    assert "invalid choice: 'analyz'" in _error(capsys, ["analyz", "--out", "x"])


def test_negative_numbers_are_values_not_options(capsys):
    err = _error(capsys, ["dispersion", "x.csv", "--seed", "-3"])
    assert "unrecognized" not in err and "required" in err
