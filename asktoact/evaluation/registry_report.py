"""``compare-policies --policy NAME[,NAME...]``: registry policies fitted on an eval run's
validation rows and reported on its test rows, from the run's stored distributions.

Per policy: its test ask rate and accuracy (a policy that asks the eval's question ends as the
eval's stored counterfactual says; a policy with its own question is answered by the oracle and
pruned within its members), the conformal coverage table (coverage on in-vocabulary rows, on all
rows, where an unseen gold is a miss, and per training-frequency bucket; mean set size,
singleton share, ask rate; for the Mondrian policy the full set's and the asked set's), and for
the execution-priced policy the measured execution loss of acting against its level alpha, with
a 95% file_name-group bootstrap interval. Outputs ``registry.json`` and ``registry.md``.
"""

from __future__ import annotations

from dataclasses import fields, replace
from pathlib import Path

import numpy as np

from asktoact.evaluation.distributions import load_distributions
from asktoact.io import write_json
from asktoact.policy import AskToAct, oracle_answer
from asktoact.policy.ask import DEFAULT_LAMBDA, Validation
from asktoact.policy.priced import acted_right, measured_risk
from asktoact.policy.questions import PAPER, QuestionTyper
from asktoact.policy.registry import NEEDS_OUTCOMES, make_policy
from asktoact.policy.set_policies import ConformalPolicy, coverage


def _rows(split) -> list[dict]:
    return [{"id": str(i), "label": str(g)} for i, g in zip(split.ids, split.golds, strict=True)]


def run_typer(run_dir) -> QuestionTyper:
    """The question map the eval run mined (its policy.json), else the rules."""
    import json

    try:
        obj = json.loads((Path(run_dir) / "policy.json").read_text(encoding="utf-8"))
        return QuestionTyper.from_dict(obj["question_map"])
    except (OSError, ValueError, KeyError):
        return QuestionTyper(protocol=PAPER)


def run_validation(dist, outcomes=None, *, lam=DEFAULT_LAMBDA, seed=42, protocol=PAPER):
    """The :class:`Validation` of a run's stored validation split."""
    val = dist.splits["validation"]
    return Validation(
        val.probs,
        dist.classes,
        val.golds,
        val.instructions,
        val.correct_now,
        val.correct_if_asked,
        train_counts=dist.train_counts,
        groups=tuple(val.groups),
        outcomes=outcomes,
        lam=lam,
        seed=seed,
        protocol=protocol,
    )


def test_outcome(policy, dist, outcomes=None, typer=None) -> dict:
    """The policy on the run's test rows: ask rate, accuracy and, with outcomes, execution
    success (module doc). ``typer``: the run's question map (the eval's questions)."""
    test = dist.splits["test"]
    agent = AskToAct(policy=policy, typer=typer or QuestionTyper(protocol=PAPER), mechanism="prune")
    outs = outcomes or [None] * len(test.golds)
    asked, right, there = [], [], []
    for i, (p, gold) in enumerate(zip(test.probs, test.golds, strict=True)):
        d = agent.decide(p, dist.classes, str(test.instructions[i]), outcomes=outs[i])
        asked.append(d.asked)
        if d.asked and d.slot_question is None and dist.mechanism != "prune":
            right.append(bool(test.correct_if_asked[i]))  # the eval's rerun: its stored outcome
            there.append(right[-1] or None)  # a wrong label's place is unknown here
            continue
        answer = oracle_answer(d.question, str(gold)) if d.asked else None
        final = agent.resolve(d, answer).final
        right.append(final == gold)
        there.append(acted_right(final, str(gold), outs[i]) if outcomes else None)
    out = {
        "n": len(asked),
        "ask_rate": float(np.mean(asked)),
        "accuracy": float(np.mean(right)),
        "always_act_accuracy": float(np.mean(test.correct_now)),
    }
    if outcomes:  # ends where the gold label would (None counts as not: a lower bound)
        out["exec_success"] = float(np.mean([bool(t) for t in there]))
        out["per_row"] = {"asked": [bool(a) for a in asked], "exec": [bool(t) for t in there]}
    return out


def head(dist, n: int | None):
    """The run's distributions with each split cut to its first ``n`` rows (None: all)."""
    if n is None:
        return dist
    cut = {
        name: type(sp)(
            **{
                f.name: getattr(sp, f.name)[:n]
                for f in fields(sp)
                if f.name not in ("first_rows", "first_probs")
            },
            first_rows=sp.first_rows[:0],
            first_probs=sp.first_probs[:0],
        )
        for name, sp in dist.splits.items()
    }
    return replace(dist, splits=cut)


def registry_report(
    run_dir,
    names,
    out_dir,
    *,
    alpha=0.1,
    frames=None,
    lam=DEFAULT_LAMBDA,
    seed=42,
    max_rows=None,
    log=print,
) -> dict:
    """Fit each named policy on the run's validation rows and report it on test (module doc);
    ``max_rows``: only the first rows of each split (executing every row's candidates costs
    about a second per row on a loaded 2-core machine)."""
    dist = head(load_distributions(run_dir), max_rows)
    outcomes = None
    if frames is not None and any(n in NEEDS_OUTCOMES for n in names):
        from asktoact.evaluation.outcome_rows import row_outcomes

        outcomes = {
            s: row_outcomes(
                _rows(dist.splits[s]),
                dist.splits[s].probs,
                dist.classes,
                frames,
                cache=Path(out_dir) / f"outcomes_{s}.jsonl",
            )
            for s in ("validation", "test")
        }
    typer = run_typer(run_dir)
    v = run_validation(
        dist, outcomes and outcomes["validation"], lam=lam, seed=seed, protocol=typer.protocol
    )
    test = dist.splits["test"]
    result = {
        "run": str(run_dir),
        "alpha": alpha,
        "frames": frames,
        "max_rows": max_rows,
        "n_validation": len(v.golds),
        "n_test": len(test.golds),
        "policies": {},
    }
    for name in names:
        log(f"  {name}")
        policy = make_policy(name)
        if hasattr(policy, "alpha"):
            policy = replace(policy, alpha=alpha)
        policy = policy.fit(v)
        entry = {
            "policy": policy.to_dict(),
            "test": test_outcome(policy, dist, outcomes and outcomes["test"]),
        }
        if isinstance(policy, ConformalPolicy):
            entry["coverage"] = coverage(
                policy, test.probs, dist.classes, test.golds, dist.train_counts
            )
        if name in NEEDS_OUTCOMES and outcomes is not None:
            entry["risk"] = measured_risk(
                policy,
                test.probs,
                dist.classes,
                list(test.golds),
                outcomes["test"],
                list(test.groups),
                seed=seed,
            )
            entry["risk_resplits"] = risk_resplits(
                dist, outcomes, alpha, seed=seed, policy=make_policy(name)
            )
        result["policies"][name] = entry
    result["paired"] = paired_differences(result, list(test.groups), seed=seed)
    out = Path(out_dir)
    write_json(out / "registry.json", result)
    (out / "registry.md").write_text("\n".join(registry_tables(result)) + "\n", encoding="utf-8")
    return result


BASE = "threshold"


def paired_differences(
    result: dict, groups: list[str], *, resamples: int = 2000, seed: int = 42
) -> dict:
    """Each policy minus the margin threshold on the same test rows: execution success and ask
    rate, with 95% file_name-group bootstrap intervals (where both have per-row outcomes)."""
    pol = result["policies"]
    base = pol.get(BASE, {}).get("test", {}).get("per_row")
    if base is None:
        return {}
    g = np.asarray(groups)
    keys, inverse = np.unique(g, return_inverse=True)
    rng = np.random.default_rng(seed)
    weights = [
        np.bincount(rng.integers(0, len(keys), len(keys)), minlength=len(keys))[inverse]
        for _ in range(resamples)
    ]
    out = {}
    for name, e in pol.items():
        rows = e["test"].get("per_row")
        if name == BASE or rows is None:
            continue
        entry = {}
        for key in ("exec", "asked"):
            d = np.asarray(rows[key], float) - np.asarray(base[key], float)
            draws = [float((w * d).sum() / w.sum()) for w in weights]
            lo, hi = np.percentile(draws, [2.5, 97.5])
            entry[key] = {"estimate": float(d.mean()), "low": float(lo), "high": float(hi)}
        out[name] = entry
    return out


def _f(x, d=4) -> str:
    return "—" if x is None else f"{x:.{d}f}"


def _iv(d: dict) -> str:
    return f"{d['estimate']:+.4f} [{d['low']:+.4f}, {d['high']:+.4f}]"


def registry_tables(result: dict) -> list[str]:
    """``registry.md``: the policies' test points, coverage table and measured risk."""
    rows = f" (first {result['max_rows']} rows of each split)" if result.get("max_rows") else ""
    lines = [
        f"# Registry policies on {result['run']}{rows}",
        "",
        f"Fitted on {result.get('n_validation')} validation rows, reported on "
        f"{result.get('n_test')} test rows; alpha {result['alpha']:g}.",
        "",
        "| policy | ask rate (Q/E) | accuracy | execution success | always act |",
        "|---|---|---|---|---|",
    ]
    for name, e in result["policies"].items():
        t = e["test"]
        lines.append(
            f"| {name} | {_f(t['ask_rate'], 3)} | {_f(t['accuracy'])} | "
            f"{_f(t.get('exec_success'))} | {_f(t['always_act_accuracy'])} |"
        )
    paired = result.get("paired") or {}
    if paired:
        lines += [
            "",
            f"Paired on the same test rows, minus {BASE} (95% file_name-group bootstrap):",
            "",
            "| policy | Δ execution success | Δ ask rate |",
            "|---|---|---|",
        ]
        for name, d in paired.items():
            lines.append(f"| {name} | {_iv(d['exec'])} | {_iv(d['asked'])} |")
    covered = [(n, e["coverage"]) for n, e in result["policies"].items() if e.get("coverage")]
    if covered:
        lines += [
            "",
            "## Conformal coverage (alpha = miscoverage; an unseen gold is a miss on all rows)",
            "",
            "| policy | sets | 1 - alpha | in-vocab | all rows | rare | medium | frequent | "
            "mean size | rare-row size | singleton | ask rate |",
            "|---" * 12 + "|",
        ]
    for name, c in covered:
        for kind in ("set", "asked"):
            if kind not in c:
                continue
            r = c[kind]
            lines.append(
                f"| {name} | {'full' if kind == 'set' else 'asked (top 5)'} | "
                f"{_f(c['target'], 2)} | {_f(r['coverage'])} | {_f(r['coverage_all_rows'])} | "
                f"{_f(r['coverage_rare'])} | {_f(r['coverage_medium'])} | "
                f"{_f(r['coverage_frequent'])} | {_f(r['mean_size'], 2)} | "
                f"{_f(r['mean_size_rare'], 1)} | {_f(r['singleton'], 3)} | "
                f"{_f(r['ask_rate'], 3)} |"
            )
    risks = {n: e["risk"] for n, e in result["policies"].items() if "risk" in e}
    if risks:
        lines += [
            "",
            "## Execution loss of acting (risk control: CRC, or RCPS with its delta)",
            "",
            "| policy | level alpha | measured loss [95% CI] | ask rate | always-act loss |",
            "|---|---|---|---|---|",
        ]
        for name, r in risks.items():
            lines.append(
                f"| {name} | {r['alpha']:g} | {_f(r['loss'])} [{_f(r['loss_low'])}, "
                f"{_f(r['loss_high'])}] | {_f(r['ask_rate'], 3)} | "
                f"{_f(r['always_act_loss'])} |"
            )
        for name, e in result["policies"].items():
            rs = e.get("risk_resplits")
            if rs:
                lines.append(
                    f"\n{name}, validation and test pooled and re-split at random by "
                    f"file_name group {rs['reps']} times (fit on one half, measured on "
                    f"the other): mean loss {rs['mean_loss']:.4f} +- {rs['se']:.4f} "
                    f"(se) against alpha {rs['alpha']:g}; at or under the level in "
                    f"{rs['share_at_or_under_level']:.2f} of the splits; mean ask rate "
                    f"{rs['mean_ask_rate']:.3f}."
                )
    return lines


def risk_resplits(
    dist, outcomes: dict, alpha: float, *, reps: int = 50, seed: int = 42, policy=None
) -> dict:
    """The risk-control guarantee as stated (exchangeable calibration and test rows): the
    validation and test rows pooled, split at random into two halves by file_name group
    ``reps`` times; the execution-priced policy fitted on one half, its execution loss of acting
    measured on the other (``policy``: an unfitted execution-priced policy of either kind,
    default CRC's). Returns the mean loss with its standard error, the share of splits
    at or under the level, and the mean ask rate."""
    from asktoact.policy.priced import ExecutionPricedPolicy

    base = policy if policy is not None else ExecutionPricedPolicy()
    val, test = dist.splits["validation"], dist.splits["test"]
    probs = np.concatenate([val.probs, test.probs])
    golds = np.concatenate([val.golds, test.golds])
    groups = np.concatenate([val.groups, test.groups])
    outs = [*outcomes["validation"], *outcomes["test"]]
    keys = np.unique(groups)
    rng = np.random.default_rng(seed)
    losses, asks = [], []
    for _ in range(reps):
        half = set(rng.permutation(keys)[: len(keys) // 2].tolist())
        cal = np.array([g in half for g in groups])
        v = Validation(
            probs[cal],
            dist.classes,
            golds[cal],
            [""] * int(cal.sum()),
            np.zeros(int(cal.sum())),
            np.zeros(int(cal.sum())),
            outcomes=[o for o, c in zip(outs, cal, strict=True) if c],
        )
        fitted = replace(base, alpha=alpha).fit(v)
        held = ~cal
        r = measured_risk(
            fitted,
            probs[held],
            dist.classes,
            list(golds[held]),
            [o for o, c in zip(outs, held, strict=True) if c],
            resamples=1,
        )
        losses.append(r["loss"])
        asks.append(r["ask_rate"])
    losses = np.asarray(losses)
    return {
        "alpha": alpha,
        "reps": reps,
        "mean_loss": float(losses.mean()),
        "se": float(losses.std(ddof=1) / np.sqrt(reps)),
        "share_at_or_under_level": float((losses <= alpha).mean()),
        "mean_ask_rate": float(np.mean(asks)),
    }
