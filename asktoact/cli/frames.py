"""``ask-to-act data frames``: re-enact every SCOUT trial and write a command-time frame per row.

Registered under ``data`` through :func:`register_data` (``asktoact.cli.data`` looks for it).
Writes ``DIR/<trial>/<utterance id>.png``, ``DIR/index.jsonl`` (command-time pose, gold-label
execution status per row) and ``DIR/summary.json`` (share of rows whose gold label executes ok,
per action kind); see :mod:`asktoact.grounding.frames`.
"""

from __future__ import annotations

import argparse
import json
import os

from asktoact.base import AskToActError

SCOUT_ROOT_ENV = "SCOUT_ROOT"


def register_data(sub: argparse._SubParsersAction) -> None:
    """Add ``frames`` to the ``data`` sub-commands."""
    p = sub.add_parser(
        "frames",
        help="re-enact all trials in MuJoCo: one command-time PNG per row and an index",
        description="Execute every trial's gold labels in corpus order and render each row's "
        "command-time front frame (for rows whose real iSCOUT image is absent).",
    )
    p.add_argument("--scout-root", default=None, help=f"corpus root (default: ${SCOUT_ROOT_ENV})")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--size", type=int, default=224, help="square frame size in px (default 224)")
    p.add_argument("--workers", type=int, default=2, help="parallel processes (default 2)")
    p.add_argument("--trials", nargs="*", default=None, help="only these trials (default: all)")
    p.add_argument("--no-frames", action="store_true", help="poses and statuses only, no PNGs")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run_frames)


def scout_root_of(args: argparse.Namespace) -> str:
    """--scout-root, else $SCOUT_ROOT, else a clear error."""
    root = args.scout_root or os.environ.get(SCOUT_ROOT_ENV)
    if not root:
        raise AskToActError(
            f"no SCOUT corpus given: pass --scout-root PATH or set {SCOUT_ROOT_ENV}"
        )
    return root


def run_frames(args: argparse.Namespace) -> int:
    """Re-enact the trials and print the summary."""
    from asktoact.episodes.reenact import ReenactConfig, reenact_all

    if args.workers < 1:
        raise AskToActError("--workers must be at least 1")
    try:
        config = ReenactConfig(size=args.size, frames=not args.no_frames)
    except ValueError as exc:
        raise AskToActError(str(exc)) from None
    summary = reenact_all(
        scout_root_of(args), args.out, config, trials=args.trials or None,
        workers=args.workers, progress=not args.no_progress,
    )  # fmt: skip
    print(format_summary(summary))
    print(f"wrote {summary['frames']} frames, index.jsonl and summary.json to {args.out}")
    return 0


def format_summary(summary: dict) -> str:
    """The gold-label execution table: rows and ok share per action kind."""
    lines = [f"{'kind':<10} {'rows':>6} {'ok':>7}  statuses"]
    for kind, s in summary["by_kind"].items():
        lines.append(
            f"{kind:<10} {s['rows']:>6} {100 * s['ok_share']:>6.1f}%  {json.dumps(s['statuses'])}"
        )
    lines.append(f"{'all':<10} {summary['rows']:>6} {100 * summary['ok_share']:>6.1f}%  "
                 f"{json.dumps(summary['statuses'])}")  # fmt: skip
    if "wall_seconds" in summary:
        lines.append(f"{summary['trials']} trials in {summary['wall_seconds']:.1f} s wall "
                     f"({summary.get('workers', 1)} workers)")  # fmt: skip
    return "\n".join(lines)
