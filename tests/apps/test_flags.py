"""The flags several commands share mean the same everywhere, and the README says what each command
takes: its table of commands and their options is each command's parser, the shared flags' help
texts are the README's, the benchmark's `--quick` is said the same in both."""

import importlib
import re

import pytest

from kernel_drake.apps import COMMANDS, cli

from helpers import ROOT

README = (ROOT / "README.md").read_text()
COMMANDS_PAGE = (ROOT / "docs" / "commands.md").read_text()


class _Parsed(Exception):
    """Raised in place of parsing: carries the command's parser."""


def parser_of(module_name: str, monkeypatch):
    """The ArgumentParser the command module's `main` builds (caught before it parses anything)."""

    def catch(self, *args, **kwargs):
        raise _Parsed(self)

    monkeypatch.setattr(cli.ArgumentParser, "parse_args", catch)
    with pytest.raises(_Parsed) as caught:
        importlib.import_module(module_name).main([])
    return caught.value.args[0]


def _options(parser) -> dict:
    """{--flag: its action} of `parser`, without --help."""
    return {o: a for a in parser._actions for o in a.option_strings if o.startswith("--") and o != "--help"}


def _readme_rows(text: str) -> dict[str, set[str]]:
    """{command: the options its row names} of the README's table of commands."""
    rows = re.findall(r"^\| `([\w-]+)` \| ((?:`[^`]+` ?)*) \|$", text, re.M)
    return {name: set(re.findall(r"`(--[\w-]+)`", cells)) for name, cells in rows}


@pytest.mark.parametrize("command", list(COMMANDS))
def test_the_readme_names_every_option_of_each_command_and_no_other(command, monkeypatch):
    rows = _readme_rows(README)
    assert command in rows, f"README's table of commands has no row for {command}"
    assert rows[command] == set(_options(parser_of(f"kernel_drake.apps.{COMMANDS[command][0]}", monkeypatch)))


@pytest.mark.parametrize("command", list(COMMANDS))
def test_a_shared_flag_has_one_meaning_and_one_help_text(command, monkeypatch):
    options = _options(parser_of(f"kernel_drake.apps.{COMMANDS[command][0]}", monkeypatch))
    for flag, text in cli.SHARED_HELP.items():
        if flag in options:
            assert options[flag].help.startswith(text), (command, flag, options[flag].help)
    if "--out" in options:
        assert options["--out"].metavar == "DIR"
    if "--set" in options:
        assert options["--set"].metavar == "PATH=VALUE" and options["--set"].default == []
    for flag in ("--json", "--quick"):
        assert flag not in options or options[flag].const is True, (command, flag)  # a switch
    assert ("--workers" in options) == ("--scheduler" in options), command


def test_the_readme_and_the_command_reference_say_the_shared_flags_as_the_help_does():
    for flag, text in cli.SHARED_HELP.items():
        assert f"`{flag}" in README and text in README, flag
        assert f"`{flag}" in COMMANDS_PAGE and text in COMMANDS_PAGE, flag


def test_every_command_that_runs_a_scenario_set_by_name_takes_set(monkeypatch):
    """A command whose argument is a scenario (or scenarios) takes --set overrides of it."""
    for command, (module, _) in COMMANDS.items():
        parser = parser_of(f"kernel_drake.apps.{module}", monkeypatch)
        positional = {a.dest for a in parser._actions if not a.option_strings}
        if positional & {"scenario", "scenarios"} or "--scenarios" in _options(parser):
            assert "--set" in _options(parser), command


def test_the_benchmarks_quick_is_said_the_same_in_the_readme_and_its_help(monkeypatch):
    quick = _options(parser_of("benchmarks.__main__", monkeypatch))["--quick"].help
    benchmarks = importlib.import_module("benchmarks.__main__")
    assert quick == f"{cli.SHARED_HELP['--quick']}: {benchmarks.QUICK}"
    minutes = re.search(r"about \d+ minutes", benchmarks.QUICK).group(0)
    assert f"python -m benchmarks --quick   # {benchmarks.QUICK}" in README and minutes in README
