"""``ask-to-act data build | fetch-scout | frames``: SCOUT++-style splits from the corpus or the
embedded generator, the public corpus itself, and the command-time frames of every row.

``data frames`` re-enacts every SCOUT trial and writes ``DIR/<trial>/<utterance id>.png``,
``DIR/index.jsonl`` (command-time pose, gold-label execution status per row) and
``DIR/summary.json`` (share of rows whose gold label executes ok, per action kind); see
:mod:`asktoact.grounding.frames`.
"""

from __future__ import annotations

import argparse
import os
import sys

from asktoact.base import AskToActError
from asktoact.cli.args import check_output, positive_int, seed_int
from asktoact.cli.multimodal import add_embedded_flag, register_frame_encoder, run_embedded_frames
from asktoact.cli.options import SCOUT_ROOT_HELP, scout_root_of
from asktoact.grounding.data import write_splits
from asktoact.grounding.scout import SCOUT_ROOT_ENV


def register(subparsers) -> None:
    """Add the ``data`` command and its subcommands."""
    parser = subparsers.add_parser("data", help="build SCOUT++-style splits, fetch the corpus")
    sub = parser.add_subparsers(dest="data_command", metavar="SUBCOMMAND")
    parser.set_defaults(func=lambda args: (parser.print_help(), 2)[1])

    build = sub.add_parser(
        "build",
        help="write train/validation/test.jsonl and stats.json",
        description="Build SCOUT++-style splits from the SCOUT corpus (--scout-root or "
        f"${SCOUT_ROOT_ENV}); with neither, write the embedded dataset.",
    )
    build.add_argument(
        "--scout-root", default=None, help=f"corpus root (default: ${SCOUT_ROOT_ENV})"
    )
    build.add_argument("--out", required=True, help="output folder")
    build.add_argument(
        "--group-by",
        choices=("file_name", "trial", "commander"),
        default="file_name",
        help="split grouping: file_name is the paper's protocol; trial/commander are stricter",
    )
    build.add_argument("--seed", type=seed_int, default=42, help="split seed (default 42)")
    build.add_argument("--embedded", action="store_true", help="ignore any corpus; embedded data")
    build.add_argument("--no-progress", action="store_true", help="no progress bar")
    build.set_defaults(func=run_build)

    fetch = sub.add_parser("fetch-scout", help="shallow-clone the public SCOUT corpus (internet)")
    fetch.add_argument("--dest", required=True, help="new or empty folder to clone into")
    fetch.add_argument("--images", action="store_true", help="also pull the Git LFS images")
    fetch.set_defaults(func=run_fetch)

    _register_frames(sub)
    register_frame_encoder(sub)  # the multimodal models' default frame CNN (issue 13)


def _register_frames(sub: argparse._SubParsersAction) -> None:
    """Add ``data frames``."""
    p = sub.add_parser(
        "frames",
        help="re-enact all trials in MuJoCo: one command-time PNG per row and an index",
        description="Execute every trial's gold labels in corpus order and render each row's "
        "command-time front frame (for rows whose real iSCOUT image is absent).",
    )
    p.add_argument("--scout-root", default=None, help=SCOUT_ROOT_HELP)
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument(
        "--size", type=positive_int, default=224, help="square frame size in px (default 224)"
    )
    p.add_argument("--workers", type=positive_int, default=2, help="parallel processes (default 2)")
    p.add_argument("--trials", nargs="*", default=None, help="only these trials (default: all)")
    p.add_argument("--no-frames", action="store_true", help="poses and statuses only, no PNGs")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_embedded_flag(p)
    p.set_defaults(func=run_frames)


def run_build(args: argparse.Namespace) -> int:
    """Build and write the splits, then print the Table I summary."""
    check_output(args.out, folder=True)
    root = None if args.embedded else (args.scout_root or os.environ.get(SCOUT_ROOT_ENV) or None)
    if root is None:
        from asktoact.grounding.embedded import build_embedded, embedded_stats

        splits = build_embedded(seed=args.seed)
        stats = embedded_stats(splits, seed=args.seed)
        print("no --scout-root or $SCOUT_ROOT: writing the embedded dataset", file=sys.stderr)
    else:
        from asktoact.grounding.scout import build_dataset

        splits, stats = build_dataset(
            root, group_by=args.group_by, seed=args.seed, progress=not args.no_progress
        )
    write_splits(args.out, splits, stats)
    from asktoact.grounding.scout import format_skips, format_table

    for line in format_skips(stats):  # every skipped row counted, with file:line examples
        print(line, file=sys.stderr)
    print(format_table(stats))
    print(f"wrote {', '.join(f'{k}.jsonl' for k in splits)} and stats.json to {args.out}")
    return 0


def run_fetch(args: argparse.Namespace) -> int:
    """Clone the corpus and say how to build from it."""
    from asktoact.grounding.fetch import fetch_scout

    path = fetch_scout(args.dest, images=args.images)
    print(f"SCOUT corpus in {path}; next: ask-to-act data build --scout-root {path} --out DIR")
    return 0


def run_frames(args: argparse.Namespace) -> int:
    """Re-enact the trials and print the summary."""
    from asktoact.episodes.reenact import ReenactConfig, format_summary, reenact_all

    if getattr(args, "embedded", False):
        return run_embedded_frames(args)

    if args.workers < 1:
        raise AskToActError("--workers must be at least 1")
    check_output(args.out, folder=True)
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
