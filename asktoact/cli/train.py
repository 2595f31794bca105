"""``ask-to-act train``: fit a text action classifier; write the model folder and its
``metrics.json`` (``ask-to-act predict`` queries one)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from asktoact.cli.args import (
    check_output,
    nonneg_float,
    nonneg_int,
    positive_float,
    positive_int,
    seed_int,
    unit_float,
)
from asktoact.cli.options import add_lazy_config_options
from asktoact.errors import AskToActError
from asktoact.grounding.models import MODELS
from asktoact.grounding.models.training import AUG_SLOTS
from asktoact.grounding.models.transformer import RECIPES
from asktoact.grounding.schema import DEFAULT_SEED
from asktoact.io import write_json

TFIDF_FLAGS = {"C": "C", "seed": "seed"}
TFIDF_CONFIG = "asktoact.grounding.models.tfidf:TfidfConfig"
TRANSFORMER_CONFIG = "asktoact.grounding.models.transformer:TransformerConfig"
TFIDF_IMAGE_CONFIG = "asktoact.grounding.models.tfidf_image:TfidfImageConfig"
FUSION_CONFIG = "asktoact.grounding.models.fusion:FusionConfig"
PARTS_CONFIG = "asktoact.grounding.models.parts:PartsConfig"
# field -> (help, type): defaults are the config dataclass's, shown by --help
TRANSFORMER_OPTIONS = {
    "text_model": ("model id or folder; none: the bundled all-MiniLM-L6-v2", str),
    "epochs": ("training epochs (at most)", positive_int),
    "patience": (
        "stop after this many epochs without a better validation accuracy; 0 = never",
        nonneg_int,
    ),
    "lr": ("AdamW learning rate", positive_float),
    "head_lr": ("the new head's learning rate; none: --lr", positive_float),
    "batch_size": ("training batch size", positive_int),
    "eval_batch_size": ("evaluation batch size", positive_int),
    "grad_accum": ("gradient accumulation steps", positive_int),
    "weight_decay": ("AdamW weight decay", nonneg_float),
    "warmup_ratio": ("linear warm-up share of the steps", unit_float),
    "max_length": ("tokens per input, longer ones are cut", positive_int),
    "fit_max_length": ("cut max length to the longest training input", bool),
    "pad_to_max_length": ("pad every batch to max length (off: dynamic padding)", bool),
    "length_bucketing": ("length-bucketed training batches", bool),
    "threads": ("torch threads, 0 = torch's own choice", nonneg_int),
    "freeze_encoder": ("train only the classification head on cached encoder features", bool),
    "label_smoothing": ("cross-entropy label smoothing", unit_float),
}
# argparse dest -> transformer config field (the same names); only options given are passed on
TRANSFORMER_FLAGS = {name: name for name in ("seed", *TRANSFORMER_OPTIONS)}
# multimodal kinds (issue 13): the image/context flags, plus the text flags each kind shares
IMAGE_FLAGS = {"image_encoder": "image_encoder", "frames": "frames", "context": "context",
               "image_weight": "image_weight", "context_weight": "context_weight"}  # fmt: skip
FUSION_FLAGS = {
    "image_encoder": "image_encoder",
    "frames": "frames",
    "freeze_text": "freeze_text",
    **{
        k: v
        for k, v in TRANSFORMER_FLAGS.items()
        if v
        in (
            "text_model",
            "epochs",
            "seed",
            "lr",
            "head_lr",
            "batch_size",
            "eval_batch_size",
            "grad_accum",
            "weight_decay",
            "warmup_ratio",
            "max_length",
            "threads",
        )
    },
}
# parts (issue 22): the TF-IDF flags, and where command-time poses come from
PARTS_FLAGS = {**TFIDF_FLAGS, "frames": "frames", "context": "context",
               "context_weight": "context_weight", "threads": "threads",
               "encoder": "encoder", "encoder_whole": "encoder_whole",
               "referring": "referring"}  # fmt: skip
PARTS_OPTIONS = {
    "encoder": (
        "parts: text features of the heads: tfidf (n-grams), minilm (n-grams plus the frozen "
        "offline all-MiniLM-L6-v2 sentence embedding) or minilm-only",
        str,
    ),
    "encoder_whole": (
        "parts: with --encoder minilm the whole-label head reads the MiniLM block too (slow)",
        bool,
    ),
    "referring": (
        "parts: multiply the first goto's target head with the ranker of the places "
        "reachable from the command-time pose (grounding/referring.py)",
        bool,
    ),
}
KIND_FLAGS = {"tfidf_image": {**TFIDF_FLAGS, **IMAGE_FLAGS, "threads": "threads"},
              "fusion": FUSION_FLAGS, "parts": PARTS_FLAGS}  # fmt: skip


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``train``."""
    _register_train(sub)


def _register_train(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("train", help="train a text action classifier and write metrics.json")
    p.add_argument("--model", choices=tuple(MODELS), default="tfidf", help="the model kind")
    p.add_argument("--data", default="embedded", help="a dataset folder, or 'embedded'")
    p.add_argument("--out", required=True, metavar="DIR", help="model folder to write")
    p.add_argument("--clar-aug", type=unit_float, default=0.55, help="augmentation prob. (0 = off)")
    p.add_argument(
        "--protocol",
        choices=tuple(AUG_SLOTS),
        default="paper",
        help="slots augmentation appends: paper = the paper's six question types' "
        "(default), open-target = also target (our extension)",
    )
    p.add_argument(
        "--seed",
        type=seed_int,
        default=DEFAULT_SEED,
        help="seed of the splits (embedded), augmentation and the fit",
    )
    p.add_argument("--limit", type=nonneg_int, default=0, help="use only the first N training rows")
    p.add_argument("--quiet", action="store_true", help="no progress bar or notes on stderr")
    add_lazy_config_options(p, TFIDF_CONFIG, {"C": ("tfidf: inverse L2 strength", positive_float)})
    t = p.add_argument_group("transformer (defaults: the default recipe, TransformerConfig)")
    t.add_argument(
        "--recipe",
        choices=tuple(RECIPES),
        default=None,
        help="transformer: default = the best measured here for the bundled MiniLM on "
        "CPU (separate head lr, 3 epochs, early stopping); paper = the paper's exact "
        "recipe (lr 1e-5, 8 epochs; roberta-base when cached). The options below "
        "change single settings on top (default: default)",
    )
    t.add_argument(
        "--baseline",
        metavar="MODEL",
        default=None,
        help="a trained model folder (e.g. TF-IDF's): after each epoch say where the "
        "run stands against its validation accuracy on the same data",
    )
    add_lazy_config_options(
        t, TRANSFORMER_CONFIG, TRANSFORMER_OPTIONS, flags={"length_bucketing": "--bucket"}
    )
    _register_multimodal(p)
    p.set_defaults(func=_train)


def _register_multimodal(p: argparse.ArgumentParser) -> None:
    m = p.add_argument_group(
        "multimodal: tfidf_image, fusion; parts reads --frames, --context, "
        "--context-weight and --encoder (docs/grounding.md)"
    )
    m.add_argument(
        "--image-encoder",
        default=None,
        help="default (the shipped frame CNN), random[:SEED], pose, none, cnn:PATH, "
        "or a CLIP vision model id/folder",
    )
    m.add_argument(
        "--frames",
        default=None,
        metavar="DIR",
        help="frames folder of `ask-to-act data frames` (default $ASKTOACT_FRAMES)",
    )
    add_lazy_config_options(
        m,
        TFIDF_IMAGE_CONFIG,
        {
            "context": (
                "tfidf_image: add the dialogue context (previous instruction, last label)",
                bool,
            ),
            "image_weight": ("tfidf_image: norm of the image block", nonneg_float),
            "context_weight": ("tfidf_image: scale of each context block", nonneg_float),
        },
    )
    add_lazy_config_options(m, PARTS_CONFIG, PARTS_OPTIONS)
    add_lazy_config_options(
        m,
        FUSION_CONFIG,
        {
            "freeze_text": (
                "fusion: freeze the text encoder too (CPU variant; only the head trains)",
                bool,
            ),
        },
    )


def _config(args: argparse.Namespace) -> dict:
    if args.model in KIND_FLAGS:
        return _multimodal_config(args)
    multimodal = [
        d
        for d in (
            "image_encoder",
            "frames",
            "context",
            "image_weight",
            "context_weight",
            "freeze_text",
            "encoder",
            "encoder_whole",
            "referring",
        )
        if getattr(args, d) is not None
    ]
    if multimodal:
        raise AskToActError(
            f"flags for --model tfidf_image/fusion/parts only: {', '.join(multimodal)}"
        )
    flags = TRANSFORMER_FLAGS if args.model == "transformer" else TFIDF_FLAGS
    config = {
        field: getattr(args, dest)
        for dest, field in flags.items()
        if getattr(args, dest) is not None
    }
    if args.model == "transformer" and args.recipe is not None:
        config["recipe"] = args.recipe
    if args.model == "tfidf":
        given = [*TRANSFORMER_FLAGS, "recipe", "baseline"]
        ignored = [d for d in given if d != "seed" and getattr(args, d) is not None]
        if ignored:
            raise AskToActError(f"flags for --model transformer only: {', '.join(ignored)}")
    if args.quiet and args.model == "transformer":
        config["progress"] = False
    return config


def _multimodal_config(args: argparse.Namespace) -> dict:
    flags = KIND_FLAGS[args.model]
    every = {
        **TRANSFORMER_FLAGS,
        **TFIDF_FLAGS,
        **IMAGE_FLAGS,
        **FUSION_FLAGS,
        **PARTS_FLAGS,
        "recipe": "recipe",
        "baseline": "baseline",
    }
    ignored = [d for d in every if d not in flags and getattr(args, d) is not None]
    if ignored:
        raise AskToActError(f"flags not used by --model {args.model}: {', '.join(ignored)}")
    config = {f: getattr(args, d) for d, f in flags.items() if getattr(args, d) is not None}
    if args.quiet and args.model == "fusion":
        config["progress"] = False
    return config


def _train(args: argparse.Namespace) -> int:
    from asktoact.grounding.data import load_splits
    from asktoact.grounding.models.integrity import check_save_target
    from asktoact.grounding.models.training import METRICS, train_and_save

    config = _config(args)
    check_output(args.out, folder=True)
    check_save_target(args.out)  # before training: a folder of other files is never replaced
    splits = load_splits(args.data, seed=args.seed)
    if args.limit:
        splits["train"] = splits["train"][: args.limit]
    if not splits.get("train"):
        raise AskToActError(f"{args.data}: the training split is empty")

    def log(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    baseline = None
    if args.baseline is not None:
        baseline = baseline_accuracy(args.baseline, splits.get("validation") or [])
        log(f"baseline {args.baseline}: val_accuracy {baseline['val_accuracy']:.4f}")
    try:
        metrics = train_and_save(
            args.model,
            config,
            splits,
            args.out,
            clar_aug=args.clar_aug,
            seed=args.seed,
            settings={"data": str(args.data), "limit": args.limit},
            log=log,
            protocol=args.protocol,
            on_epoch=None if baseline is None else against_baseline(baseline, log),
        )
        if baseline is not None:
            metrics["baseline"] = baseline
            write_json(Path(args.out) / METRICS, metrics)
    except ValueError as exc:  # bad settings from config validation
        raise AskToActError(str(exc)) from None
    shown = {k: v for k, v in metrics.items() if k not in ("settings", "history")}
    print(json.dumps(shown, indent=2))
    print(f"wrote {args.out}/model.json and metrics.json", file=sys.stderr)
    return 0


def baseline_accuracy(folder: str, val_rows: list[dict]) -> dict:
    """The validation accuracy of a trained model folder on this run's validation rows."""
    from asktoact.grounding.models import evaluate, load_model

    if not val_rows:
        raise AskToActError("--baseline needs a validation split to compare on")
    result = evaluate(load_model(folder), val_rows)
    return {"model": str(folder), "val_accuracy": result["accuracy"], "val_n": result["n"]}


def against_baseline(baseline: dict, log):
    """An epoch hook that says how far the epoch's validation accuracy is from the baseline's."""

    def hook(entry: dict) -> None:
        acc = entry.get("val_accuracy")
        if acc is None:
            return
        gap = (acc - baseline["val_accuracy"]) * 100
        where = "above" if gap > 0 else "below" if gap < 0 else "level with"
        log(
            f"epoch {entry['epoch']}: val_accuracy {acc:.4f}, {abs(gap):.2f} points {where} the "
            f"baseline's {baseline['val_accuracy']:.4f}"
        )

    return hook
