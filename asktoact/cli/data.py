"""``ask-to-act data build | fetch-scout``: SCOUT++-style splits from the corpus or the
embedded generator, and the public corpus itself (``data frames`` is added by
:mod:`asktoact.cli.frames`)."""

from __future__ import annotations

import argparse
import os
import sys

from asktoact.cli.frames import register_data as register_frames
from asktoact.grounding.data import write_splits

SCOUT_ROOT_ENV = "SCOUT_ROOT"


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
    build.add_argument("--seed", type=int, default=42, help="split seed (default 42)")
    build.add_argument("--embedded", action="store_true", help="ignore any corpus; embedded data")
    build.add_argument("--no-progress", action="store_true", help="no progress bar")
    build.set_defaults(func=run_build)

    fetch = sub.add_parser("fetch-scout", help="shallow-clone the public SCOUT corpus (internet)")
    fetch.add_argument("--dest", required=True, help="new or empty folder to clone into")
    fetch.add_argument("--images", action="store_true", help="also pull the Git LFS images")
    fetch.set_defaults(func=run_fetch)

    register_frames(sub)  # `data frames`, owned by the re-enactment code


def run_build(args: argparse.Namespace) -> int:
    """Build and write the splits, then print the Table I summary."""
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
    from asktoact.grounding.scout import format_table

    print(format_table(stats))
    print(f"wrote {', '.join(f'{k}.jsonl' for k in splits)} and stats.json to {args.out}")
    return 0


def run_fetch(args: argparse.Namespace) -> int:
    """Clone the corpus and say how to build from it."""
    from asktoact.grounding.fetch import fetch_scout

    path = fetch_scout(args.dest, images=args.images)
    print(f"SCOUT corpus in {path}; next: ask-to-act data build --scout-root {path} --out DIR")
    return 0
