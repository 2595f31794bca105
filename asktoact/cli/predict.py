"""``ask-to-act predict``: the top-k labels of one command, with their probabilities and the
top-1/top-2 margin (:func:`asktoact.policy.signals.margin`, the signal the ask policy reads)."""

from __future__ import annotations

import argparse
import json
import sys

from asktoact.cli.args import positive_int
from asktoact.errors import AskToActError


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``predict``."""
    from asktoact.grounding.models.base import TOP_K

    p = sub.add_parser("predict", help="print the top-k labels of one command")
    p.add_argument(
        "--model",
        default=None,
        metavar="DIR",
        help="a trained model folder (default: the demo's cached TF-IDF model, "
        "trained once on the embedded data, as `demo` uses)",
    )
    p.add_argument("text", nargs="+", help="the command, e.g. 'turn a bit left'")
    p.add_argument("--k", type=positive_int, default=TOP_K, help="how many labels to print")
    p.add_argument("--json", action="store_true", help="print one JSON object instead")
    p.set_defaults(func=run_predict)


def run_predict(args: argparse.Namespace) -> int:
    """Print the top-k labels and the margin (as JSON with --json)."""
    import numpy as np

    from asktoact.episodes.session import load_or_demo_model
    from asktoact.policy.signals import margin, top_k

    text = " ".join(args.text)
    if not text.strip():
        raise AskToActError("empty command: give the words to classify")
    if args.model is None:
        print(
            "predict: no --model, using the demo's cached TF-IDF model (embedded data)",
            file=sys.stderr,
        )
    from asktoact.grounding.reader import command_text

    clf = load_or_demo_model(args.model, log=lambda m: print(m, file=sys.stderr))
    # read as the live loop reads it: self-repairs applied, spoken turn amounts in degrees
    read = command_text(text)
    if read != text and not args.json:
        print(f"predict: read as \u201c{read}\u201d", file=sys.stderr)
    probs = np.asarray(clf.predict_proba([read])[0], dtype=np.float64)
    top = [(str(clf.classes_[i]), float(probs[i])) for i in top_k(probs, args.k)]
    gap = float(margin(probs))
    if args.json:
        out = {"text": text, "read": read, "top": [list(t) for t in top], "margin": gap}
        print(json.dumps(out))
        return 0
    for label, prob in top:
        print(f"{prob:.4f}  {label}")
    print(f"margin  {gap:.4f}")
    return 0
