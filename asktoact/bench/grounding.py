"""Classifier benchmark: training wall time, one-command latency, batch throughput, peak memory.

``ask-to-act bench grounding [--data DIR] [--models tfidf,transformer,parts]`` trains each model on the
training split (or loads saved folders with ``--load``) in its own fresh process, so each peak
RSS is that model's own, and prints one table: training time beside the validation and test
accuracy it bought. ``--tfidf-solvers fast,sklearn`` trains the TF-IDF model with each solver
in the same run (the machine may be shared: compare ratios; the 1-minute load is printed). ``--speed-study`` times transformer training
steps under each CPU option (fixed vs fitted max length, dynamic padding, length bucketing,
threads, frozen encoder) and prints the estimated seconds per epoch of each.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import os
import resource
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor

from asktoact.cli.args import nonneg_int, positive_int, unit_float
from asktoact.errors import AskToActError
from asktoact.grounding.schema import DEFAULT_SEED


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``bench grounding``."""
    parser.add_argument("--data", default="embedded", help="dataset folder or 'embedded'")
    parser.add_argument("--models", default="tfidf,transformer", help="comma-separated kinds")
    parser.add_argument(
        "--load",
        action="append",
        default=[],
        metavar="DIR",
        help="benchmark a saved model folder instead of training (repeatable)",
    )
    parser.add_argument("--text-model", default="", help="transformer: model id or folder")
    parser.add_argument(
        "--epochs", type=positive_int, default=1, help="transformer epochs (default 1)"
    )
    parser.add_argument(
        "--limit", type=nonneg_int, default=0, help="first N training rows (0 = all)"
    )
    parser.add_argument("--clar-aug", type=unit_float, default=0.55)
    parser.add_argument(
        "--tfidf-solvers",
        default="fast",
        help="tfidf: comma-separated solvers to train, e.g. fast,sklearn",
    )
    parser.add_argument("--repeats", type=positive_int, default=50, help="latency repetitions")
    parser.add_argument("--threads", type=nonneg_int, default=0, help="torch threads (0 = default)")
    parser.add_argument(
        "--speed-study",
        action="store_true",
        help="time transformer training steps under each CPU option",
    )
    parser.add_argument(
        "--steps", type=positive_int, default=20, help="speed study: steps per option"
    )
    parser.add_argument("--json", action="store_true", help="print JSON lines instead of a table")
    parser.add_argument(
        "--frames",
        default="",
        metavar="DIR",
        help="tfidf_image/fusion/parts: frames folder (default $ASKTOACT_FRAMES)",
    )
    parser.add_argument(
        "--image-encoder",
        default="default",
        help="tfidf_image/fusion: image encoder (default: the shipped frame CNN)",
    )


BENCH_KINDS = ("tfidf", "transformer", "tfidf_image", "fusion", "parts")


def _peak_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _latency_and_throughput(clf, texts: list[str], repeats: int) -> dict:
    one = texts[0]
    clf.predict_proba([one])  # warm-up
    times = []
    for i in range(repeats):
        start = time.perf_counter()
        clf.predict_proba([texts[i % len(texts)]])
        times.append((time.perf_counter() - start) * 1000.0)
    batch = (texts * math.ceil(64 / len(texts)))[:64]
    rounds, start = 0, time.perf_counter()
    while rounds < 3 or time.perf_counter() - start < 2.0:
        clf.predict_proba(batch)
        rounds += 1
    q = statistics.quantiles(times, n=20)
    return {
        "latency_p50_ms": round(statistics.median(times), 2),
        "latency_p95_ms": round(q[18], 2),
        "throughput_b64_per_s": round(64 * rounds / (time.perf_counter() - start), 1),
    }


def _bench_one(job: dict) -> dict:
    """One model in a fresh process: train (or load), then latency and throughput."""
    import torch

    from asktoact.bench.multimodal import multimodal_latency
    from asktoact.grounding.data import load_splits
    from asktoact.grounding.models import load_model, make_model
    from asktoact.grounding.models.training import fit_timed, prepare_rows
    from asktoact.grounding.observations import observe_splits

    if job["threads"]:
        torch.set_num_threads(job["threads"])
    splits = load_splits(job["data"])
    texts = [r["instruction"] for r in (splits["validation"] or splits["train"])[:256]]
    result = {"model": job.get("load") or job["kind"], "threads": torch.get_num_threads()}
    if job.get("load"):
        clf = load_model(job["load"])
    else:
        rows = prepare_rows(splits, job["clar_aug"], DEFAULT_SEED)["train"]
        rows = rows[: job["limit"]] if job["limit"] else rows
        config = {}
        if job["kind"] in ("transformer", "fusion"):
            config = {"epochs": job["epochs"], "progress": False, "text_model": job["text_model"]}
        if job["kind"] in ("tfidf_image", "fusion"):  # multimodal (issue 13)
            config.update(image_encoder=job["image_encoder"], frames=job["frames"])
        if job["kind"] == "parts" and job["frames"]:  # command-time poses (issue 22)
            config.update(frames=job["frames"])
        if job.get("solver"):
            config = {"solver": job["solver"]}
            result["solver"] = job["solver"]
        clf = make_model(job["kind"], config or None)
        rows = observe_splits(clf, {"train": rows}, predicted=False)["train"]
        # the parts model chooses its combination of heads on validation, as `train` does
        val = (
            observe_splits(clf, {"validation": splits["validation"]})["validation"]
            if (job["kind"] == "parts" and splits["validation"])
            else None
        )
        result["train_rows"] = len(rows)
        result["load_1min"] = round(os.getloadavg()[0], 2)  # the machine is shared: say how busy
        result["train_seconds"] = round(fit_timed(clf, rows, val), 2)
        if getattr(clf, "n_iter_", None):
            result["iterations"] = clf.n_iter_
        result.update(_accuracy(clf, splits))
    result.update(_latency_and_throughput(clf, texts, job["repeats"]))
    held = observe_splits(clf, {"validation": (splits["validation"] or splits["train"])[:256]})
    result.update(multimodal_latency(clf, held["validation"], job["repeats"]))
    result.update(_parts_latency(clf, held["validation"], job["repeats"]))
    result["peak_rss_mib"] = round(_peak_mib(), 1)
    return result


def _parts_latency(clf, rows: list[dict], repeats: int) -> dict:
    """A parts model's one-command latency with its observation (pose, room), of
    ``predict_proba`` and of ``predict_parts``; {} for other kinds."""
    if not hasattr(clf, "predict_parts") or not rows:
        return {}
    obs = [r.get("frame") for r in rows]
    texts = [r["instruction"] for r in rows]
    out = {}
    for name, fn in (("pose", clf.predict_proba), ("parts", clf.predict_parts)):
        fn(texts[:1], images=obs[:1])  # warm-up
        times = []
        for i in range(repeats):
            start = time.perf_counter()
            fn([texts[i % len(texts)]], images=[obs[i % len(obs)]])
            times.append((time.perf_counter() - start) * 1000.0)
        out[f"latency_{name}_p50_ms"] = round(statistics.median(times), 2)
        out[f"latency_{name}_p95_ms"] = round(statistics.quantiles(times, n=20)[18], 2)
    return out


def _accuracy(clf, splits: dict) -> dict:
    """Validation and test accuracy: what the training time bought (text models only)."""
    from asktoact.grounding.models.training import score_splits
    from asktoact.grounding.observations import observe_splits

    if getattr(clf, "uses_images", False):
        return {}  # multimodal models need each row's observation: `ask-to-act train` scores them
    scores = score_splits(clf, observe_splits(clf, splits))  # the parts model reads the pose
    return {k: round(scores[k], 4) for k in ("val_accuracy", "test_accuracy") if k in scores}


def _in_fresh_process(fn, job: dict) -> dict:
    from asktoact import situated

    # the fresh process gets the goto-target ranker's places as the command line's does
    with ProcessPoolExecutor(
        max_workers=1, mp_context=mp.get_context("spawn"), initializer=situated.install
    ) as pool:
        return pool.submit(fn, job).result()


def _print_rows(results: list[dict], as_json: bool) -> None:
    if as_json:
        for r in results:
            print(json.dumps(r))
        return
    cols = list(dict.fromkeys(k for r in results for k in r))
    print("  ".join(f"{c:>18}" for c in cols))
    for r in results:
        print("  ".join(f"{str(r.get(c, '-')):>18}" for c in cols))


def _speed(args: argparse.Namespace) -> list[dict]:
    import torch

    from asktoact.grounding.data import load_splits
    from asktoact.grounding.models.speed import speed_study
    from asktoact.grounding.models.training import prepare_rows

    if args.threads:
        torch.set_num_threads(args.threads)
    rows = prepare_rows(load_splits(args.data), args.clar_aug, DEFAULT_SEED)["train"]
    rows = rows[: args.limit] if args.limit else rows
    if not rows:
        raise AskToActError(f"{args.data}: the training split is empty")
    return speed_study(rows, text_model=args.text_model, steps=max(args.steps, 1))


def run(args: argparse.Namespace) -> int:
    """Run the benchmark and print what it measured."""
    base = {
        "data": args.data,
        "epochs": args.epochs,
        "limit": args.limit,
        "threads": args.threads,
        "clar_aug": args.clar_aug,
        "repeats": max(args.repeats, 2),
        "text_model": args.text_model,
        "frames": args.frames,
        "image_encoder": args.image_encoder,
    }
    if args.speed_study:
        _print_rows(_speed(args), args.json)
        return 0
    jobs = [dict(base, load=folder) for folder in args.load]
    if not jobs:
        kinds = [k.strip() for k in args.models.split(",") if k.strip()]
        unknown = [k for k in kinds if k not in BENCH_KINDS]
        if unknown or not kinds:
            raise AskToActError(f"unknown model kinds: {', '.join(unknown) or '(none)'}")
        solvers = [s.strip() for s in args.tfidf_solvers.split(",") if s.strip()]
        jobs = [
            dict(base, kind=k, solver=s) for k in kinds for s in (solvers if k == "tfidf" else [""])
        ]
    results = []
    for job in jobs:
        print(f"benchmarking {job.get('load') or job['kind']} ...", file=sys.stderr, flush=True)
        results.append(_in_fresh_process(_bench_one, job))
    _print_rows(results, args.json)
    return 0
