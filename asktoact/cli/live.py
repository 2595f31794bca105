"""Options and viewer plumbing shared by the commands that run episodes live (``demo``, ``run``).

Not a command: ``asktoact.cli.demo`` and ``asktoact.cli.run`` each register their own command
and call these. Session options come from :class:`~asktoact.episodes.session.SessionConfig`
(defaults there), recording options from
:class:`~asktoact.recording.recorder.RecordingConfig`. Prose (where the recording went, the web
viewer's address) goes to stderr, so stdout keeps only a command's result.
"""

from __future__ import annotations

import argparse
import socket
import sys
from pathlib import Path

from asktoact.cli.args import port, seed_int, unit_float
from asktoact.cli.options import add_config_options
from asktoact.errors import AskToActError
from asktoact.interrupts import at_exit, deferred

SESSION_OPTIONS = ("policy", "policy_poses", "tau", "world", "start", "seed", "size")
"""The :class:`~asktoact.episodes.session.SessionConfig` fields that are options of ``demo`` and
``run`` (their help is on the fields)."""
WEB_PORT = 9090  # the web viewer page's port on 127.0.0.1


def say(*parts, **kw) -> None:
    """Prose for the person at the terminal: stderr, so stdout stays machine-readable."""
    print(*parts, file=sys.stderr, flush=True, **kw)


def add_session_options(
    p: argparse.ArgumentParser, model_help: str, model_required: bool = False
) -> None:
    """The session options (model, policy, world, ...) and the live viewer options; a required
    ``--model`` shows as required in the usage line."""
    from asktoact.episodes.session import SessionConfig
    from asktoact.policy.mechanisms import MECHANISMS
    from asktoact.recording.config import RecordingConfig

    p.add_argument("--model", default=None, metavar="DIR", help=model_help, required=model_required)
    from asktoact.policy.registry import policy_help

    add_config_options(
        p,
        SessionConfig,
        SESSION_OPTIONS,
        types={"tau": unit_float, "seed": seed_int},
        metavars={"policy": "NAME|FILE", "policy_poses": "DIR|reenact"},
        fills={"names": policy_help()},
    )
    p.add_argument(
        "--mechanism",
        choices=tuple(MECHANISMS),
        default=None,
        help="the mechanism (default: demo fill, the answer written into the "
        "action; run the policy's; prune and rerun are the paper's)",
    )
    p.add_argument("--spawn", action="store_true", help="stream to a native Rerun viewer")
    p.add_argument("--serve", action="store_true", help="serve the web viewer on 127.0.0.1")
    p.add_argument("--web-port", type=port, default=WEB_PORT, help="port of the web viewer page")
    add_config_options(p, RecordingConfig, ("grpc_port", "log_process"), types={"grpc_port": port})


def session_config(args: argparse.Namespace):
    """The :class:`SessionConfig` of the parsed options."""
    from dataclasses import fields

    from asktoact.episodes.session import SessionConfig

    return SessionConfig(**{f.name: getattr(args, f.name) for f in fields(SessionConfig)})


def check_ports(args: argparse.Namespace) -> None:
    """With --spawn or --serve, the ports must be free; the error names the port and its flag."""
    wanted = []
    if args.serve:
        wanted = [(args.web_port, "--web-port"), (args.grpc_port, "--grpc-port")]
    elif args.spawn:
        wanted = [(args.grpc_port, "--grpc-port")]
    for number, flag in wanted:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            try:
                s.bind(("127.0.0.1", number))
            except OSError:
                raise AskToActError(
                    f"port {number} on 127.0.0.1 is in use: pass {flag} with a free port"
                ) from None


def record_path(args: argparse.Namespace, command: str) -> tuple[str | None, bool]:
    """(the recording's path, whether it replaces an existing file): ``--record FILE``, a new
    time-stamped file under ``recordings/`` for ``--record`` alone (``demo``: always, unless
    ``--record`` names one), or None when nothing is recorded; checked before any work."""
    import os

    from asktoact.cli.args import check_output
    from asktoact.recording.names import default_recording

    path = args.record
    if path == AUTO_RECORD:
        path = str(default_recording(command))
    check_output(path, option="--record", suffix=".rrd")
    return path, bool(path) and os.path.lexists(path)


AUTO_RECORD = "auto"
"""``--record`` without a file: a new time-stamped recording (see :func:`record_path`)."""


def add_record_option(p: argparse.ArgumentParser, command: str, always: bool) -> None:
    """``--record [FILE.rrd]``: a named file, or a new ``recordings/<command>-<time>.rrd``
    (``always``: also when the option is not given)."""
    from asktoact.recording.names import LATEST, RECORDINGS_DIR

    new = f"{RECORDINGS_DIR}/{command}-YYYYmmdd-HHMMSS.rrd, a new file each run"
    latest = f"{RECORDINGS_DIR}/{LATEST} points at the newest"
    if always:
        text = f"recording file (default: {new}; {latest})"
    else:
        text = f"record to FILE.rrd; --record alone: {new} (default: none; {latest})"
    p.add_argument(
        "--record",
        nargs="?",
        const=AUTO_RECORD,
        default=AUTO_RECORD if always else None,
        metavar="FILE.rrd",
        help=text,
    )


def recording_config(args: argparse.Namespace, path: str | None):
    """The recording settings, or None when nothing is recorded or viewed."""
    from asktoact.recording.config import RecordingConfig

    if path is None and not (args.spawn or args.serve):
        return None
    try:
        return RecordingConfig(
            path=path,
            spawn=args.spawn,
            serve=args.serve,
            grpc_port=args.grpc_port,
            log_process=args.log_process,
        )
    except ValueError as exc:
        raise AskToActError(str(exc)) from None


def start_web(args: argparse.Namespace, runner):
    """With --serve: the web viewer page (127.0.0.1) on the run's live gRPC stream."""
    if not args.serve or runner.recorder is None:
        return None
    from asktoact.recording.viewer import WebViewerServer

    server = WebViewerServer(runner.recorder.urls["grpc"], web_port=args.web_port).start()
    at_exit(server.stop)  # never leave the viewer server behind (SIGTERM: asktoact/interrupts)
    say(f"web viewer: {server.url}")
    return server


def close(runner, web) -> None:
    """Close the recording and stop the web viewer (after an interruption)."""
    if runner.recorder is not None:
        with deferred():  # a second Ctrl-C cannot cut the close short
            runner.recorder.close()
    if web is not None:
        web.stop()


def finish(runner, path: str | None, web=None, replaced: bool = False) -> None:
    """Close the recording, point ``latest.rrd`` beside it at it, say where it is (and that it
    replaced a file, when ``--record`` named an existing one), and with --serve keep serving
    until Ctrl-C."""
    if runner.recorder is None:
        return
    with deferred(then_raise=True):  # Ctrl-C during the close: the file completes, then stops
        runner.recorder.close()
    if path and getattr(runner.recorder, "saved", True):  # a run without episodes writes none
        from asktoact.recording.names import point_latest

        size = Path(path).stat().st_size
        latest = point_latest(path)
        note = " (it replaced the file that was there)" if replaced else ""
        say(
            f"recording: {path} ({size / 1024:.0f} KiB){note}, and {latest} points at it; view it "
            f"with `ask-to-act view` (or `--list`, `--screenshot`, `--video`)"
        )
    if web is not None:
        say(f"serving {web.url} until Ctrl-C")
        try:
            web.serve_until_interrupted()
        finally:
            web.stop()
            say("stopped serving")
