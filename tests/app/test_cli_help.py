"""Every command's --help, and the rules every parser follows: no prefix matching of options,
every default shown, machine output alone on stdout."""

from __future__ import annotations

import argparse
import json

import pytest

from asktoact.cli.main import COMMAND_MODULES, build_parser, main


def _walk(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()):
    """(command words, parser) for the parser and every sub-parser below it."""
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _walk(sub, (*path, name))


COMMANDS = [path for path, _ in _walk(build_parser())]


def test_every_registered_module_adds_a_command():
    top = {path[0] for path in COMMANDS if len(path) == 1}
    assert len(top) >= len(COMMAND_MODULES)  # a module registers at least its own command
    assert {"labels", "data", "train", "predict", "eval", "sim", "demo", "run"} <= top


@pytest.mark.parametrize("path", COMMANDS, ids=lambda p: " ".join(p) or "ask-to-act")
def test_help_exits_0_and_shows_every_default(path, capsys):
    assert main([*path, "--help"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("usage: ask-to-act")
    parser = dict(_walk(build_parser()))[path]
    assert parser.allow_abbrev is False
    for action in parser._actions:
        default = action.default
        if not action.option_strings or default in (None, argparse.SUPPRESS) or default is False:
            continue
        if action.help == argparse.SUPPRESS or isinstance(default, bool) or default == []:
            continue
        shown = parser.formatter_class(prog="x")._expand_help(action)
        assert "default" in shown, (path, action.option_strings, shown)


def test_a_mistyped_option_is_an_error_not_a_prefix_match(tmp_path, capsys):
    rec = tmp_path / "demo.rrd"
    assert main(["demo", "--interactiv", "--record", str(rec)]) == 2
    assert "unrecognized arguments: --interactiv" in capsys.readouterr().err
    assert not rec.exists()  # nothing ran, nothing was overwritten
    assert main(["eval", "--mod", "m", "--out", str(tmp_path / "x")]) == 2


def test_labels_parse_takes_several_labels_one_json_line_each(capsys):
    assert main(["labels", "parse", "turn right 90,", "photo"]) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [d["canonical"] for d in lines] == ["turn right 90 degrees", "send image"]


def test_old_flags_name_their_replacement(capsys):
    assert main(["run", "--model", "m", "--episodes", "3"]) == 2
    assert "--limit N" in capsys.readouterr().err
    assert main(["sim", "render", "--out", "x.png"]) == 2
    assert "--png FILE.png" in capsys.readouterr().err
