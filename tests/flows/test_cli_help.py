"""The command line as a new user reads it: ``--version``, help text, messages in users' words."""

from __future__ import annotations

import re
from importlib.metadata import version
from typing import Any

import pytest
import typer
from typer.testing import CliRunner

from flows.cli import app
from flows.methods import METHODS

runner = CliRunner()


def _commands(group: Any, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    """Every command and group of the CLI, as the words that name it."""
    out: list[tuple[str, ...]] = [prefix]
    for name, cmd in group.commands.items():
        if getattr(cmd, "commands", None) is not None:  # a group
            out += _commands(cmd, (*prefix, name))
        else:
            out.append((*prefix, name))
    return out


COMMANDS = _commands(typer.main.get_command(app))


def test_version_names_the_package_and_its_models() -> None:
    r = runner.invoke(app, ["--version"])
    assert r.exit_code == 0, r.output
    assert r.output.strip() == f"walk2map {version('walk2map')} (shipped models: w2m-cascade-2.1)"


def test_every_command_is_listed() -> None:
    names = {c for c in COMMANDS if c}
    assert {("plan",), ("plan-many",), ("plans", "show"), ("db", "upgrade"), ("demo",)} <= names


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: " ".join(c) or "w2m")
def test_help_shows_value_types_only_for_options_that_take_one(command: tuple[str, ...]) -> None:
    r = runner.invoke(app, [*command, "--help"])
    assert r.exit_code == 0, r.output
    assert "<bool>" not in r.output  # a flag takes no value
    assert re.search(r"^\s*--help\s+Show this message and exit\.", r.output, re.M), r.output


@pytest.mark.parametrize("command", [("plan",), ("plan-many",)])
def test_method_help_names_every_method(command: tuple[str, ...]) -> None:
    text = " ".join(runner.invoke(app, [*command, "--help"]).output.split())
    for name in METHODS:
        assert re.search(rf"(?<![\w-]){re.escape(name)}(?![\w-])", text), name
