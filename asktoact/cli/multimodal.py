"""``ask-to-act data frame-encoder`` and ``data frames --embedded``: the pieces the multimodal
models need that are built, not trained per model (docs/grounding.md, "Multimodal").

``frame-encoder`` renders frames at random poses in our own worlds and trains the default frame
CNN on simulator-known targets (:mod:`asktoact.episodes.frame_encoder`); ``frames --embedded``
renders the command-time frames of the embedded dataset's rows
(:mod:`asktoact.episodes.embedded_frames`).
"""

from __future__ import annotations

import argparse
import json

from asktoact.cli.args import check_output, positive_int


def register_frame_encoder(sub: argparse._SubParsersAction) -> None:
    """Add ``data frame-encoder``."""
    from asktoact.grounding.images import DEFAULT_WEIGHTS

    p = sub.add_parser(
        "frame-encoder",
        help="train the default frame CNN on frames rendered at random poses in our worlds",
        description="Render frames at random free poses of scenes/main.toml and train.toml "
        "(no corpus data), train a small CNN on room, heading, wall distance ahead and doorway "
        "in view, and write its weights (float16 safetensors) with a JSON card.",
    )
    p.add_argument("--out", default=str(DEFAULT_WEIGHTS), help="weights file to write")
    p.add_argument("--frames", type=positive_int, default=8000, help="rendered frames")
    p.add_argument("--epochs", type=positive_int, default=25)
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=run_frame_encoder)


def run_frame_encoder(args: argparse.Namespace) -> int:
    """Build the encoder and print its held-out target metrics."""
    from asktoact.episodes.frame_encoder import EncoderTrainConfig, build_default_encoder

    check_output(args.out)
    cfg = EncoderTrainConfig(frames=args.frames, epochs=args.epochs, seed=args.seed)
    card = build_default_encoder(args.out, cfg)
    print(json.dumps(card["held_out"], indent=2))
    print(f"wrote {args.out} and its .json card")
    return 0


def add_embedded_flag(parser: argparse.ArgumentParser) -> None:
    """``data frames --embedded``: render frames for the embedded dataset instead."""
    parser.add_argument("--embedded", action="store_true",
                        help="render the embedded dataset's rows (no corpus needed)")  # fmt: skip


def run_embedded_frames(args: argparse.Namespace) -> int:
    """Render the embedded dataset's command-time frames and print the summary."""
    from asktoact.episodes.embedded_frames import render_embedded
    from asktoact.episodes.reenact import ReenactConfig, format_summary

    check_output(args.out, folder=True)
    summary = render_embedded(args.out, ReenactConfig(size=args.size), trials=args.trials or None,
                              workers=args.workers, progress=not args.no_progress)  # fmt: skip
    print(format_summary(summary))
    print(f"wrote {summary['frames']} frames, index.jsonl and summary.json to {args.out}")
    return 0
