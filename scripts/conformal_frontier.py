"""Rare-label coverage against mean set size, on validation rows only (issue 23).

Frequency-bucket (Mondrian) LAC sets from an ``ask-to-act eval`` run's stored distributions:
medium and frequent labels at miscoverage 0.1, labels never seen in training at the marginal
threshold (Ding et al.'s null cluster), and the rare labels' (1-9 training rows) own level swept.
Cross-fitted: the temperature and the thresholds are fitted on half the validation file_name
groups and measured on the other half, both ways, over four random halvings; test rows are
never read. ``--score``: ``joint`` (1 - p of the label), ``parts`` (1 - the smallest marginal
probability of the label's parts, marginalised through the grammar: sets over parts composed
into labels with one joint calibration), or ``hybrid`` (the geometric mean of the two).

    python scripts/conformal_frontier.py RUN_DIR [--score joint|parts|hybrid]
"""

from __future__ import annotations

import argparse

import numpy as np

from asktoact.evaluation.distributions import load_distributions
from asktoact.policy.calibration import apply_temperature, fit_temperature
from asktoact.policy.conformal import bucket_of, set_threshold

LEVELS = (0.6, 0.5, 0.4, 0.3, 0.2, 0.15, 0.1)
SPLITS = 4


def part_floor(p: np.ndarray, classes: list[str]) -> np.ndarray:
    """(N, C): per label, the smallest marginal probability of any of its parts."""
    from asktoact.grounding.models.parts_universe import head_values

    values = [head_values(c) for c in classes]
    out = np.ones_like(p)
    for head in sorted({h for v in values for h in v}):
        names = sorted({v[head] for v in values if head in v})
        col = np.array([names.index(v[head]) if head in v else -1 for v in values])
        has = col >= 0
        onehot = np.zeros((len(classes), len(names)))
        onehot[np.flatnonzero(has), col[has]] = 1.0
        marginal = p @ onehot
        out[:, has] = np.minimum(out[:, has], marginal[:, col[has]])
    return out


def conformity(p: np.ndarray, classes: list[str], score: str) -> np.ndarray:
    if score == "joint":
        return p
    floor = part_floor(p, classes)
    return floor if score == "parts" else np.sqrt(p * floor)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run")
    ap.add_argument("--score", choices=("joint", "parts", "hybrid"), default="joint")
    args = ap.parse_args()
    d = load_distributions(args.run)
    val, classes = d.splits["validation"], d.classes
    counts = np.asarray(d.train_counts)
    label_bucket = np.array(["unseen" if n == 0 else bucket_of(int(n)) for n in counts])
    index = {c: i for i, c in enumerate(classes)}
    gold = np.array([index.get(g, -1) for g in val.golds])
    gold_bucket = np.where(gold < 0, "oov", label_bucket[np.maximum(gold, 0)])
    groups = np.asarray(val.groups)
    keys = np.unique(groups)
    got = {a: [] for a in LEVELS}
    for rep in range(SPLITS):
        half = set(np.random.default_rng(100 + rep).permutation(keys)[: len(keys) // 2])
        a_side = np.array([g in half for g in groups])
        for fit, ev in ((a_side, ~a_side), (~a_side, a_side)):
            p = apply_temperature(val.probs, fit_temperature(val.probs[fit], gold[fit]))
            s = 1.0 - conformity(p, classes, args.score)
            k = fit & (gold >= 0)
            sg, sb = s[k, gold[k]], gold_bucket[k]
            thr = {b: set_threshold(sg[sb == b], 0.1) for b in ("medium", "frequent")}
            thr["unseen"] = set_threshold(sg, 0.1)
            for level in LEVELS:
                th = dict(thr, rare=set_threshold(sg[sb == "rare"], level))
                member = s[ev] <= np.array([th[b] for b in label_bucket])[None, :]
                ge = gold[ev]
                hit = (ge >= 0) & member[np.arange(len(ge)), np.maximum(ge, 0)]
                size, rare = member.sum(axis=1), gold_bucket[ev] == "rare"
                got[level].append(
                    (
                        hit[rare].mean(),
                        hit.mean(),
                        size.mean(),
                        size[rare].mean(),
                        (size > 1).mean(),
                    )
                )
    p = apply_temperature(val.probs, fit_temperature(val.probs, gold))
    pg = p[np.arange(len(gold)), np.maximum(gold, 0)]
    rank = np.where(gold >= 0, (p > pg[:, None]).sum(axis=1) + 1, 10**9)
    rare_rows = gold_bucket == "rare"
    tops = ", ".join(f"top-{k} {np.mean(rank[rare_rows] <= k):.3f}" for k in (1, 3, 5, 50))
    print(f"{args.run}: rare-gold validation rows ({rare_rows.sum()}) ranked {tops}")
    print(f"{args.run} ({args.score} score; validation, cross-fitted over {2 * SPLITS} halves)")
    print(
        "| rare level | rare coverage | all-row coverage | mean size | size on rare rows | ask rate |"
    )
    print("|---|---|---|---|---|---|")
    for level in LEVELS:
        m = np.mean(got[level], axis=0)
        print(f"| {level} | {m[0]:.3f} | {m[1]:.3f} | {m[2]:.2f} | {m[3]:.1f} | {m[4]:.3f} |")


if __name__ == "__main__":
    main()
