"""The ``ask-to-act`` command line: one registry of subcommand modules, each owning its parsing.

Every command module exposes ``register(subparsers)``; it adds its own top-level command (and
that command's sub-commands, never another module's) and sets ``func`` to a callable taking the
parsed namespace and returning an exit code. To add a command: write ``asktoact/cli/<name>.py``
and add one line to :data:`COMMAND_MODULES`. Every parser is a
:class:`~asktoact.cli.options.CommandParser` (no option abbreviations, defaults in help).
Command-line parsing lives only in these modules; the library packages never read ``sys.argv``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys

from asktoact import interrupts, situated
from asktoact.cli.args import check_outputs_apart
from asktoact.cli.options import CommandParser
from asktoact.errors import AskToActError

# One explicit registry of subcommand modules, in the order they appear in --help.
COMMAND_MODULES: tuple[str, ...] = (
    "asktoact.cli.labels",  # labels parse
    "asktoact.cli.data",  # data build | fetch-scout | frames
    "asktoact.cli.train",  # train
    "asktoact.cli.predict",  # predict
    "asktoact.cli.evaluate",  # eval (offline Ask-to-Act evaluation)
    "asktoact.cli.eval_report",  # eval-report
    "asktoact.cli.sweep",  # sweep (one eval per grid cell, local processes or Ray)
    "asktoact.cli.compare",  # compare-policies (every ask policy on the stored episodes)
    "asktoact.cli.sim",  # sim run | render | worlds | reenact
    "asktoact.cli.eval_exec",  # eval-exec (execution-level evaluation)
    "asktoact.cli.demo",  # demo
    "asktoact.cli.run",  # run
    "asktoact.cli.bench",  # bench <target>
    "asktoact.cli.view",  # view FILE.rrd (open, list, screenshot, video of a recording)
)


def _quiet_environment() -> None:
    """Keep every run offline and free of usage-data collection."""
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
    os.environ.setdefault("RERUN_ANALYTICS", "false")
    os.environ.setdefault("TOKENIZERS_PARALLELISM", "false")
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # Ray's usage reporting stays off


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser from the registered subcommand modules."""
    parser = CommandParser(
        prog="ask-to-act",
        description="Ask-to-Act: act now or ask one clarification question, then act.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the process exit status."""
    _quiet_environment()
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a usage error (2): a status, as from a command
        return int(exc.code or 0)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    interrupts.install()  # SIGTERM ends a command as Ctrl-C does (asktoact/interrupts.py)
    situated.install()  # the goto-target ranker's places (asktoact/situated.py)
    interrupts.forget()  # what is on disk is said per command
    stopped: KeyboardInterrupt | None = None
    try:
        check_outputs_apart(args)  # no --out into a --model / --data folder, for every command
        code = int(args.func(args) or 0)
    except AskToActError as exc:
        print(f"error: {exc}", file=sys.stderr)
        code = 2
    except KeyboardInterrupt as exc:
        stopped, code = exc, interrupts.exit_status(exc)
    except BrokenPipeError:  # stdout piped into a reader that is gone (`| head`): no traceback
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115
        code = 141
    interrupts.defer_during_exit()  # Ctrl-C in an exit hook: noted, never "Exception ignored"
    if stopped is None:
        return code
    signum = getattr(stopped, "signum", signal.SIGINT)
    try:  # the last line says which signal and what is on disk
        print(interrupts.last_words(signum), file=sys.stderr, flush=True)
    except OSError:
        pass
    return interrupts.exit_status(signum=signum)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
