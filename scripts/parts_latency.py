"""Per-command latency of saved parts models (docs/grounding.md, the MiniLM encoder).

Each command is grounded alone with its command-time observation (pose and room from the
frames index), new to the model's MiniLM embedding cache (the live case); p50 and p95 of
``predict_proba`` and ``predict_parts`` over the first test commands of a dataset:

    ASKTOACT_FRAMES=runs/frames python scripts/parts_latency.py --data runs/scout_paper \
        runs/parts_tfidf runs/parts_minilm
"""

from __future__ import annotations

import argparse
import json
import statistics
import time


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="+", help="saved parts model folders")
    parser.add_argument("--data", required=True, help="dataset folder")
    parser.add_argument("--n", type=int, default=150, help="test commands (the first is warm-up)")
    args = parser.parse_args()

    import torch

    from asktoact.grounding.data import load_splits
    from asktoact.grounding.models import load_model
    from asktoact.grounding.observations import observe_splits

    torch.set_num_threads(1)
    splits = load_splits(args.data)
    for folder in args.models:
        clf = load_model(folder)
        rows = observe_splits(clf, {"test": splits["test"][: args.n]})["test"]
        texts, obs = [r["instruction"] for r in rows], [r.get("frame") for r in rows]
        clf.predict_proba(texts[:1], images=obs[:1])  # warm-up (loads MiniLM when used)
        out = {"model": folder, "n": len(texts) - 1}
        for name, fn in (("proba", clf.predict_proba), ("parts", clf.predict_parts)):
            times = []
            for text, o in zip(texts[1:], obs[1:], strict=True):
                if getattr(clf, "_sentence", None) is not None:
                    clf._sentence._cache.clear()  # every command new, as in the live loop
                start = time.perf_counter()
                fn([text], images=[o])
                times.append((time.perf_counter() - start) * 1e3)
            out[f"{name}_p50_ms"] = round(statistics.median(times), 2)
            out[f"{name}_p95_ms"] = round(statistics.quantiles(times, n=20)[18], 2)
        print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
