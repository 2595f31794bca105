"""Grounding and asking when the words are wrong: the Experiment 4 rows of a ``data build
--text asr`` dataset, scored with the corrected text and with what the recogniser heard
(``ask-to-act eval --heard``).

The ask policy (tau, question map, calibration) is fitted on validation with the corrected
text, as in :func:`~asktoact.evaluation.evaluate.evaluate`; then the same agent runs the test
split's Experiment 4 rows that have spoken forms three times: with the corrected instruction,
with the recogniser's text (``asr``: digits as digits) and with its normalised form (numbers
spelled out, as the transcribers write). Reported, with paired group-bootstrap intervals:

- always-act and Ask-to-Act accuracy for each text;
- the ask rate on rows where the recogniser was wrong vs right (``asr_correct``);
- the drop the heard text costs (corrected minus heard, always-act) and the share of it asking
  recovers ((heard with asking - heard always-act) / drop), answered by the oracle;
- where the wizard asked and the commander's reply was heard too, the real-reply variant
  (:func:`~asktoact.evaluation.scout_answers.run_one` on the heard first command and the heard
  reply), held-out rows only.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from asktoact.errors import ArtifactError
from asktoact.evaluation.bootstrap import bootstrap_mean, bootstrap_means, paired_difference
from asktoact.grounding.spoken import EXPERIMENT
from asktoact.io import write_json, write_jsonl

TEXT_FORMS = ("transcribed", "asr", "normalized")
SPOKEN_FILE = "spoken_eval.json"
SPOKEN_EPISODES = "spoken_episodes.jsonl"


def corrected(rows: list[dict]) -> list[dict]:
    """Rows whose instruction is the corrected text (the spoken rows' ``instruction_transcribed``)."""
    return [
        {**r, "instruction": r.get("instruction_transcribed") or r["instruction"]} for r in rows
    ]


def spoken_rows(rows: list[dict]) -> list[dict]:
    """The Experiment 4 rows that carry spoken forms."""
    return [r for r in rows if r.get("experiment") == EXPERIMENT and r.get("instruction_asr")]


def _ci(values, groups, seed) -> dict:
    return bootstrap_mean(np.asarray(values, dtype=float), groups, seed=seed).to_dict()


def _rate(values, mask, groups, seed) -> dict:
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return {"n": 0}
    return _ci(np.asarray(values)[mask], [g for g, m in zip(groups, mask, strict=True) if m], seed)


def recovery(now_corr, now_heard, ask_heard, groups, seed) -> dict:
    """The share of the heard text's always-act drop that asking recovers, with its interval
    (group bootstrap; draws whose drop is not positive are left out of the interval)."""
    est, draws = bootstrap_means([now_corr, now_heard, ask_heard], groups, seed=seed)
    drop, got = est[0] - est[1], est[2] - est[1]
    d_drop, d_got = draws[:, 0] - draws[:, 1], draws[:, 2] - draws[:, 1]
    ok = d_drop > 1e-12
    share = float(got / drop) if drop > 1e-12 else None
    low, high = (
        np.quantile(d_got[ok] / d_drop[ok], [0.025, 0.975])
        if ok.sum() >= 100
        else (float("nan"), float("nan"))
    )
    return {
        "drop": float(drop),
        "recovered": float(got),
        "share": share,
        "share_low": float(low),
        "share_high": float(high),
        "draws_with_a_drop": int(ok.sum()),
        "resamples": len(draws),
    }


def summarize(results: dict[str, list], rows: list[dict], seed: int) -> dict:
    """The table of :data:`TEXT_FORMS` x (always-act, Ask-to-Act, ask rate) and the
    wrong-vs-right split; ``results``: form -> episode records on ``rows``."""
    groups = [str(r.get("file_name") or r["id"]) for r in rows]
    wrong = np.array([not r["asr_correct"] for r in rows])
    col = {}
    for form, eps in results.items():
        col[form] = {
            "now": np.array([e.top1 == e.gold_label for e in eps], dtype=float),
            "ask": np.array([e.correct for e in eps], dtype=float),
            "asked": np.array([e.asked for e in eps], dtype=float),
        }
    out = {
        "n": len(rows),
        "groups": len(set(groups)),
        "asr_wrong": int(wrong.sum()),
        "asr_wrong_share": float(wrong.mean()),
        "forms": {},
    }
    for form, c in col.items():
        out["forms"][form] = {
            "always_act": _ci(c["now"], groups, seed),
            "ask_to_act": _ci(c["ask"], groups, seed),
            "ask_rate": _ci(c["asked"], groups, seed),
            "ask_rate_asr_wrong": _rate(c["asked"], wrong, groups, seed),
            "ask_rate_asr_right": _rate(c["asked"], ~wrong, groups, seed),
            "always_act_asr_wrong": _rate(c["now"], wrong, groups, seed),
            "ask_to_act_asr_wrong": _rate(c["ask"], wrong, groups, seed),
        }
    base = col["transcribed"]
    for form in ("asr", "normalized"):
        c = col[form]
        out["forms"][form]["drop_always_act"] = paired_difference(
            base["now"], c["now"], groups, seed=seed
        ).to_dict()
        out["forms"][form]["drop_ask_to_act"] = paired_difference(
            base["ask"], c["ask"], groups, seed=seed
        ).to_dict()
        out["forms"][form]["asking_gain"] = paired_difference(
            c["ask"], c["now"], groups, seed=seed
        ).to_dict()
        out["forms"][form]["recovery"] = recovery(base["now"], c["now"], c["ask"], groups, seed)
    return out


def real_replies(agent, model, classes, splits: dict, oracle, seed: int) -> dict:
    """The real-reply variant on held-out wizard rows whose first command and reply were heard:
    corrected words vs heard (normalised) words, the same agent and question."""
    from asktoact.evaluation.scout_answers import run_one, summarize_rows, wizard_rows

    rows = [
        r
        for r in wizard_rows(splits)
        if r["split"] != "train"
        and r.get("first_command_normalized")
        and r.get("commander_answer_normalized")
    ]
    if not rows:
        return {"n": 0}
    heard = [
        {
            **r,
            "first_command": r["first_command_normalized"],
            "commander_answer": r["commander_answer_normalized"],
        }
        for r in rows
    ]
    fixed = [run_one(agent, model, classes, r, oracle) for r in rows]
    wrong = [run_one(agent, model, classes, r, oracle) for r in heard]
    return {"corrected": summarize_rows(fixed, seed), "heard": summarize_rows(wrong, seed)}


def evaluate_spoken(cfg, out_dir: str | Path, *, log=print) -> dict:
    """Run the corrected-vs-heard evaluation (``cfg``: an
    :class:`~asktoact.evaluation.evaluate.EvalConfig` whose data was built with ``--text
    asr``) and write ``spoken_eval.json`` and ``spoken_episodes.jsonl``; returns the JSON."""
    from asktoact.evaluation import evaluate as ev
    from asktoact.grounding.data import load_splits
    from asktoact.grounding.models import load_model
    from asktoact.policy import ThresholdPolicy
    from asktoact.policy.ask import Validation
    from asktoact.policy.calibration import Calibration, gold_index

    model, info = ev.MemoModel(load_model(cfg.model)), ev._model_info(cfg.model)
    classes = [str(c) for c in model.classes_]
    splits = {k: corrected(v) for k, v in load_splits(cfg.data, seed=cfg.seed).items()}
    rows = spoken_rows(splits[cfg.split])
    if not rows:
        raise ArtifactError(
            f"{cfg.data}: no Experiment 4 {cfg.split} rows with spoken forms; "
            "build the data with `ask-to-act data build --text asr`"
        )
    val = ev.score_rows(model, splits["validation"])
    typer = ev._typer(cfg, val, classes, info)
    probe = ev.eval_agent(cfg, typer, ThresholdPolicy(tau=0.0))
    answer = ev.make_answerer(cfg, classes)
    now, if_asked = ev.counterfactual(probe, model, val, classes, answer)
    calib = Calibration.fit(cfg.calibration, val.probs, gold_index(val.golds, classes))
    val = ev.Scored(val.rows, calib.apply(val.probs))
    validation = Validation(
        val.probs,
        classes,
        val.golds,
        val.instructions,
        now,
        if_asked,
        train_counts=ev.train_counts(splits["train"], classes),
        groups=tuple(str(r.get("file_name") or r["id"]) for r in val.rows),
        lam=cfg.lam,
        seed=cfg.seed,
        protocol=cfg.protocol,
        folds=cfg.folds,
    )
    policy, _, best = ev.fit_policy(cfg, validation)
    agent = ev.eval_agent(cfg, typer, policy)
    log(f"{len(rows)} Experiment 4 {cfg.split} rows with spoken forms; tau {best['tau']}")
    results, episodes = {}, []
    for form in TEXT_FORMS:
        form_rows = [{**r, "instruction": r[f"instruction_{form}"]} for r in rows]
        scored = ev.score_rows(model, form_rows)
        scored = ev.Scored(scored.rows, calib.apply(scored.probs))
        results[form] = ev.run_episodes(agent, model, scored, classes, answer, "oracle")
        episodes += [
            {**e.to_dict(), "text": form, "asr_correct": r["asr_correct"]}
            for e, r in zip(results[form], rows, strict=True)
        ]
    out = {
        "model": str(cfg.model),
        "model_name": info["model_name"],
        "data": str(cfg.data),
        "split": cfg.split,
        "mechanism": cfg.mechanism,
        "policy": cfg.policy,
        "lambda": cfg.lam,
        "tau": best["tau"],
        "seed": cfg.seed,
        "calibration": calib.to_dict(),
        "summary": summarize(results, rows, cfg.seed),
        "real_replies": real_replies(
            replace(agent, policy=ThresholdPolicy(tau=1.0)),
            model,
            classes,
            splits,
            answer,
            cfg.seed,
        ),
    }
    write_jsonl(Path(out_dir) / SPOKEN_EPISODES, episodes)
    write_json(Path(out_dir) / SPOKEN_FILE, out)
    return out


def format_spoken(result: dict) -> str:
    """The summary as a markdown table (docs/data.md quotes it)."""
    s = result["summary"]
    f = lambda d: f"{d['estimate']:.3f} [{d['low']:.3f}, {d['high']:.3f}]" if d.get("n") else "-"  # noqa: E731
    lines = [
        f"Experiment 4 {result['split']} rows with spoken forms: {s['n']} ({s['groups']} "
        f"groups), recogniser wrong on {s['asr_wrong']} ({100 * s['asr_wrong_share']:.1f}%); "
        f"{result['model_name']}, {result['mechanism']}, tau {result['tau']}",
        "",
        "| text | always-act | Ask-to-Act | ask rate | ask rate, ASR wrong | ask rate, ASR right |",
        "|---|---|---|---|---|---|",
    ]
    for form, m in s["forms"].items():
        lines.append(
            f"| {form} | {f(m['always_act'])} | {f(m['ask_to_act'])} | "
            f"{f(m['ask_rate'])} | {f(m['ask_rate_asr_wrong'])} | {f(m['ask_rate_asr_right'])} |"
        )
    lines.append("")
    for form in ("asr", "normalized"):
        m = s["forms"][form]
        r = m["recovery"]
        share = (
            "n/a"
            if r["share"] is None
            else f"{r['share']:.2f} [{r['share_low']:.2f}, {r['share_high']:.2f}]"
        )
        lines.append(
            f"- {form}: always-act drop {f(m['drop_always_act'])}, asking gains "
            f"{f(m['asking_gain'])}, share of the drop recovered {share}; drop left "
            f"with asking on both texts {f(m['drop_ask_to_act'])}"
        )
    rr_ = result.get("real_replies", {})
    if rr_.get("heard", {}).get("n"):
        c, h = rr_["corrected"], rr_["heard"]
        lines.append(
            f"- real replies ({h['n']} held-out wizard rows): corrected words "
            f"always-act {f(c['always_act'])}, with the reply {f(c['real_answers'])}; "
            f"heard words always-act {f(h['always_act'])}, with the heard reply "
            f"{f(h['real_answers'])}, oracle {f(h['oracle'])}"
        )
    return "\n".join(lines)
