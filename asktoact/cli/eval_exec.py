"""``ask-to-act sim reenact`` (one SCOUT trial) and ``ask-to-act eval-exec`` (execution-level
evaluation of an ``episodes.jsonl``).

``sim reenact`` is registered under ``sim`` through :func:`register_sim` (``asktoact.cli.sim``
looks for it); ``eval-exec`` is a top-level command through :func:`register`.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from asktoact.base import AskToActError
from asktoact.cli.frames import format_summary, scout_root_of


def register_sim(cmds: argparse._SubParsersAction) -> None:
    """Add ``reenact`` to the ``sim`` sub-commands."""
    p = cmds.add_parser(
        "reenact",
        help="execute one SCOUT trial's gold labels in order; command-time pose and frame per row",
    )
    p.add_argument("--scout-root", default=None, help="corpus root (default: $SCOUT_ROOT)")
    p.add_argument("--trial", required=True, help="trial name, e.g. p2.05_main1")
    p.add_argument("--out", type=Path, help="write PNGs, index.jsonl and summary.json here")
    p.add_argument("--size", type=int, default=224, help="square frame size in px (default 224)")
    p.add_argument("--json", action="store_true", help="print the records as JSON lines")
    p.set_defaults(func=run_reenact)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the top-level ``eval-exec`` command."""
    p = sub.add_parser(
        "eval-exec",
        help="execute final and gold labels from each row's command-time pose; score end poses",
    )
    p.add_argument("--episodes", required=True, type=Path, help="episodes.jsonl of `eval`")
    p.add_argument("--scout-root", default=None, help="corpus root (default: $SCOUT_ROOT)")
    p.add_argument("--frames", type=Path, help="frames folder of `data frames` (command-time "
                   "poses); without it each row's trial is re-enacted (poses only)")  # fmt: skip
    p.add_argument("--out", required=True, type=Path, help="output folder")
    p.add_argument("--workers", type=int, default=2, help="parallel processes (default 2)")
    p.add_argument("--limit", type=int, default=None, help="only the first N episodes")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run_eval_exec)


def run_reenact(args: argparse.Namespace) -> int:
    """Re-enact one trial and print one line per row and the summary."""
    from asktoact.base import write_json, write_jsonl
    from asktoact.episodes.reenact import ReenactConfig, reenact_trial, summarize
    from asktoact.grounding.frames import INDEX_FILE, SUMMARY_FILE

    try:
        config = ReenactConfig(size=args.size)
    except ValueError as exc:
        raise AskToActError(str(exc)) from None
    records = reenact_trial(scout_root_of(args), args.trial, config, args.out)
    summary = summarize(records)
    if args.out is not None:
        write_jsonl(args.out / INDEX_FILE, records)
        write_json(args.out / SUMMARY_FILE, summary)
    for r in records:
        if args.json:
            print(json.dumps(r))
            continue
        p = r["pose"]
        why = f"  ({r['reason']})" if r["status"] != "ok" else ""
        print(f"{r['id']:<22} ({p['x']:6.2f}, {p['y']:6.2f}, {p['yaw_deg']:7.1f}) "
              f"{r['status']:<11} {r['label']}{why}")  # fmt: skip
    if not args.json:
        print(format_summary(summary))
        if args.out is not None:
            print(f"wrote {sum(1 for r in records if r['frame'])} frames and index to {args.out}")
    return 0


def run_eval_exec(args: argparse.Namespace) -> int:
    """Execution-level evaluation; prints the summary table."""
    from asktoact.episodes.exec_eval import ExecEvalConfig, evaluate_episodes, format_exec_summary

    if args.workers < 1:
        raise AskToActError("--workers must be at least 1")
    summary = evaluate_episodes(
        args.episodes, scout_root_of(args), args.out, ExecEvalConfig(),
        frames_dir=args.frames, workers=args.workers, limit=args.limit,
        progress=not args.no_progress,
    )  # fmt: skip
    print(format_exec_summary(summary))
    print(f"wrote results.jsonl and summary.json to {args.out}")
    return 0
