"""Real answers: Ask-to-Act on the SCOUT rows where the human wizard asked, answered by the
commander's real reply instead of the oracle (``ask-to-act eval --answers scout``).

Each such row (``wizard_asked``) holds the commander's words before the wizard's request
(``first_command``), the wizard's question (``wizard_question``) and the commander's reply
(``commander_answer``). An episode starts from ``first_command`` and always asks (the wizard
did). The question's type is the wizard's, read by :func:`wizard_question_type`, where it can be
read and is one of the protocol's types; otherwise the agent's own question for the leading pair.
The reply is then used as the mechanism needs it:

- **prune**, **fill** and **parts**: the reply read by the one reply reader
  (:func:`asktoact.grounding.reader.read_answer`) for the asked slot (fill and parts also get
  every other slot value the reply names; parts grounds a reply that is a command of its own
  again, with the first command); a closed question accepts only an offered option or
  "neither"; a reply the reader cannot use is "no usable answer" (the top-1 stays);
- **rerun**: the reply's words appended as they are (``Clarification: <slot> = <reply>``), then
  the classifier's new argmax.

The same episodes are also resolved with the oracle's answer to the same question, so the two
accuracies are paired on the same rows.

**By exchange** (:func:`exchanges`, :func:`run_exchange`): rows that share command and reply
(a compound exchange, "turn left and take a picture" -> "ninety degrees", becomes one row per
sub-action) are one exchange with one reply; a final label succeeds when it matches any gold
clause of its exchange (and, reported beside it, all of them in order). The oracle there
answers as a person would (:func:`person_oracle`): the asked part's value from the clause
that has it, never "no value" where another clause of the exchange has one. Rows of the training split are reported apart: the model
saw their final instruction with its label, so only validation and test rows are held out.
"""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np

from asktoact.errors import ArtifactError
from asktoact.evaluation.bootstrap import bootstrap_mean, paired_difference
from asktoact.grounding.data import load_splits
from asktoact.grounding.labels import append_clarification, canonicalize
from asktoact.grounding.reader import Answer, read_answer
from asktoact.io import write_json, write_jsonl
from asktoact.policy import AskToAct, ThresholdPolicy
from asktoact.policy.oracle import NEITHER, NO_VALUE, oracle_answer
from asktoact.policy.parts import part_question_for
from asktoact.policy.questions import PAPER, PROTOCOL_TYPES, QUESTION_TYPES, build_question

# (question type, pattern over the intent of the wizard question), first match wins.
WIZARD_TYPES = (
    ("image_request", r"\b(?:picture|photo|image)\b"),
    (
        "angle",
        r"\b(?:how far|how much|how many degrees)\b.*\b(?:turn|rotate|pivot|spin)"
        r"|\bhow many degrees\b|\bwhat angle\b|\bdegrees\b",
    ),
    ("distance", r"\bhow (?:far|much|many feet)\b|\bcloser\b|\bfeet\b"),
    ("direction", r"\bwhich (?:way|direction)\b|\bleft or (?:the )?right\b"),
    ("traversal", r"\b(?:through|into) (?:it|the doorway|that doorway)\b.*\bor\b"),
    (
        "target",
        r"\bwhich (?:doorway|door|room|wall|one|barrel|object|hallway)\b|\bthe one\b"
        r"|\bdo you mean\b",
    ),
)
"""Rules reading a wizard's free-text question as a question type (None when none matches:
"Can you rephrase that?", "Could you break it down for me?"), applied to the question's intent
(:func:`question_intent`) first, then to the whole question."""
_INTENT_START = re.compile(r"\b(?:how|which|what|where|should|do you|would you|did you|can you)\b")
_INTENT_END = re.compile(
    r"\s*(?:,|\bafter\b|\bbefore\b|\bonce\b|\bwhen\b|\bthen\b"
    r"|\bhaving\b|\bfrom\b|\bsince\b)"
)
EXAMPLES = 12


def question_intent(text: str) -> str:
    """The part of a wizard's question that asks: from its first question word to the first
    clause about something else ("How far should I move forward after turning 15 degrees?" ->
    "how far should i move forward"), so a number mentioned in passing does not type it."""
    t = str(text or "").lower()
    m = _INTENT_START.search(t)
    if m is None:
        return t
    rest = t[m.start() :]
    end = _INTENT_END.search(rest, 3)
    return rest[: end.start()] if end else rest


def wizard_question_type(text: str) -> str | None:
    """The question type of a SCOUT wizard's question, or None when it cannot be read: the
    question's intent decides, the whole question only where the intent names no type."""
    for t in (question_intent(text), str(text or "").lower()):
        qtype = next((qt for qt, pattern in WIZARD_TYPES if re.search(pattern, t)), None)
        if qtype is not None:
            return qtype
    return None


def wizard_rows(splits: dict[str, list[dict]]) -> list[dict]:
    """The rows where the wizard asked and the commander replied, tagged with their split."""
    return [
        {**r, "split": name}
        for name, rows in splits.items()
        for r in rows
        if r.get("wizard_asked") and r.get("first_command") and r.get("commander_answer")
    ]


def real_answer(question, reply: str, heard: str | None = None) -> Answer:
    """The commander's real reply to ``question``, read by the one reply reader
    (:func:`asktoact.grounding.reader.read_answer`); ``heard``: the wizard's words, which the
    commander answered ("yes" to "Should I turn 30 degrees right?" accepts that proposal)."""
    return read_answer(replace(question, text=heard) if heard else question, reply)


def _question(agent: AskToAct, decision, row: dict):
    """The wizard's question type where readable and in the protocol, else the agent's; under
    ``parts`` the question about the part of that type worth most."""
    qtype = wizard_question_type(row.get("wizard_question", ""))
    top = decision.top_labels
    if qtype is None or qtype not in PROTOCOL_TYPES[agent.typer.protocol]:
        return decision.question, "agent"
    if agent.mechanism == "parts":
        slot = QUESTION_TYPES[qtype]
        if slot == "confirmation":
            return decision.question, "agent"
        closed = agent.typer.protocol == PAPER
        return part_question_for(
            decision.probs, decision.classes, slot, closed_target=closed
        ), "wizard"
    return build_question(
        qtype, top[0], top[1] if len(top) > 1 else top[0], agent.typer.protocol
    ), "wizard"


def _argmax(model, classes, text: str) -> str:
    return classes[int(np.argmax(model.predict_proba([text])[0]))]


def _resolve_real(agent: AskToAct, model, classes, d, first: str, q, ans: Answer) -> str:
    """The final label the real reply leads to, as the mechanism uses a reply."""
    rerun = lambda text: model.predict_proba([text])[0]  # noqa: E731
    if agent.mechanism == "rerun":
        return _argmax(model, classes, append_clarification(first, q.slot, ans.text or ""))
    if ans.cancel:
        return d.top_labels[0]  # offline: a call-off keeps the top-1 (nothing better to score)
    if agent.mechanism == "parts":
        return agent.resolve(d, ans.value, rerun=rerun, slots=ans.slots, command=ans.command).final
    if agent.mechanism == "fill":
        return agent.resolve(d, ans.value, rerun=rerun, slots=ans.slots).final
    return agent.resolve(d, ans.value, rerun=rerun).final


def person_oracle(question, golds) -> str:
    """The oracle answering as a person would for an exchange with several gold clauses: the
    asked part's value in the clause it concerns, never "no value" (or "neither", or "no" to a
    picture) where another clause of the exchange has that value."""
    answers = [oracle_answer(question, g) for g in golds]
    for a in answers:
        if a not in (NO_VALUE, NEITHER) and not (question.slot == "image" and a == "no"):
            return a
    if question.proposed is not None and "yes" in answers:
        return "yes"
    return answers[0]


def run_one(agent: AskToAct, model, classes, row: dict, oracle) -> dict:
    """One wizard row: always-act, the real reply and the oracle's answer to the same question."""
    first = row["first_command"]
    probs = model.predict_proba([first])[0]
    d = agent.decide(probs, classes, first, force_ask=True)
    q, qsource = _question(agent, d, row)
    d = replace(d, question=q)  # the same decision, asked this question
    reply = row["commander_answer"]
    ans = real_answer(q, reply, row.get("wizard_question"))
    real = _resolve_real(agent, model, classes, d, first, q, ans)
    oracle_value = oracle(d, row)
    rerun = lambda text: model.predict_proba([text])[0]  # noqa: E731
    by_oracle = agent.resolve(d, oracle_value, rerun=rerun).final
    gold = row["label"]
    return {
        "id": row["id"],
        "split": row["split"],
        "group": row.get("file_name") or row["id"],
        "first_command": first,
        "wizard_question": row.get("wizard_question", ""),
        "reply": reply,
        "gold": gold,
        "question_source": qsource,
        "question": q.to_dict(),
        "real_value": ans.value,
        "real_status": ans.status,
        "oracle_value": oracle_value,
        "top1": d.top_labels[0],
        "real_final": real,
        "oracle_final": by_oracle,
        "always_act": d.top_labels[0] == gold,
        "real_correct": real == gold,
        "oracle_correct": by_oracle == gold,
        "instruction_top1_correct": _argmax(model, classes, row["instruction"]) == gold,
    }


def exchanges(rows: list[dict]) -> list[dict]:
    """The wizard rows grouped into exchanges: one command, one question, one reply, the gold
    label of every sub-action row (a compound reply's rows share command and reply)."""
    groups: dict[tuple, dict] = {}
    for r in rows:
        key = (
            r["split"],
            str(r.get("file_name") or r["id"]).rsplit("/", 1)[0],
            r["first_command"],
            r["commander_answer"],
        )
        ex = groups.setdefault(key, {**r, "ids": [], "golds": []})
        ex["ids"].append(r["id"])
        ex["golds"].append(r["label"])
    return list(groups.values())


def exchange_scores(final: str, golds: list[str]) -> tuple[bool, bool]:
    """(the final label matches one gold clause of the exchange, it matches all of them)."""
    golds_c = [canonicalize(g) for g in golds]
    f = canonicalize(final)
    return f in golds_c, f == canonicalize(", ".join(golds_c))


def run_exchange(agent: AskToAct, model, classes, ex: dict) -> dict:
    """One exchange: the real reply and the person-like oracle, on the same question."""
    first = ex["first_command"]
    d = agent.decide(model.predict_proba([first])[0], classes, first, force_ask=True)
    q, qsource = _question(agent, d, ex)
    d = replace(d, question=q)
    ans = real_answer(q, ex["commander_answer"], ex.get("wizard_question"))
    real = _resolve_real(agent, model, classes, d, first, q, ans)
    oracle_value = person_oracle(q, ex["golds"])
    rerun = lambda text: model.predict_proba([text])[0]  # noqa: E731
    by_oracle = agent.resolve(d, oracle_value, rerun=rerun).final
    now_any, now_all = exchange_scores(d.top_labels[0], ex["golds"])
    real_any, real_all = exchange_scores(real, ex["golds"])
    oracle_any, oracle_all = exchange_scores(by_oracle, ex["golds"])
    return {
        "ids": ex["ids"],
        "split": ex["split"],
        "group": ex.get("file_name") or ex["id"],
        "first_command": first,
        "wizard_question": ex.get("wizard_question", ""),
        "reply": ex["commander_answer"],
        "golds": ex["golds"],
        "question_source": qsource,
        "question": q.to_dict(),
        "answer": ans.to_dict(),
        "oracle_value": oracle_value,
        "top1": d.top_labels[0],
        "real_final": real,
        "oracle_final": by_oracle,
        "always_act": now_any,
        "real_correct": real_any,
        "oracle_correct": oracle_any,
        "always_act_all": now_all,
        "real_correct_all": real_all,
        "oracle_correct_all": oracle_all,
    }


EXEC_KEYS = {"always_act": "top1", "real_answers": "real_final", "oracle": "oracle_final"}
"""The execution-equivalent exchange scores: the final label of each answer source."""


def exchange_execution(done: list[dict], index: dict[str, dict], cache) -> int:
    """Mark each exchange whose command-time pose the frames ``index`` has (by its first row's
    id) with ``exec``: for each answer source, whether its final label executes like one gold
    clause (``any``) and like the gold clauses in order (``all``) from that pose, through
    ``cache`` (an :class:`~asktoact.evaluation.equivalence.ExecutionCache`). Returns how many
    exchanges were scored; one whose pose the robot cannot be put at is not."""
    from asktoact.errors import AskToActError
    from asktoact.grounding.labels import canonicalize

    scored = 0
    for ex in done:
        rec = next((index[i] for i in ex["ids"] if index.get(i, {}).get("pose")), None)
        if rec is None:
            continue
        golds = [canonicalize(g) for g in ex["golds"]]
        whole = canonicalize(", ".join(golds))
        try:
            ex["exec"] = {
                name: {
                    "any": any(cache.same(rec["world"], rec["pose"], ex[key], g) for g in golds),
                    "all": cache.same(rec["world"], rec["pose"], ex[key], whole),
                }
                for name, key in EXEC_KEYS.items()
            }
        except AskToActError:
            ex.pop("exec", None)
            continue
        scored += 1
    return scored


def summarize_exchange_execution(done: list[dict], seed: int) -> dict:
    """Execution-equivalent exchange accuracies (the scored exchanges only), with intervals."""
    rows = [r for r in done if "exec" in r]
    if not rows:
        return {"n": 0}
    groups = [r["group"] for r in rows]

    def col(name: str, how: str) -> np.ndarray:
        return np.array([r["exec"][name][how] for r in rows], float)

    out = {"n": len(rows), "groups": len(set(groups))}
    for how, key in (("any", "any_clause"), ("all", "all_clauses")):
        out[key] = {n: bootstrap_mean(col(n, how), groups, seed=seed).to_dict() for n in EXEC_KEYS}
        out[key]["real_minus_oracle"] = paired_difference(
            col("real_answers", how), col("oracle", how), groups, seed=seed
        ).to_dict()
    return out


def summarize_exchanges(done: list[dict], seed: int) -> dict:
    """Exchange accuracies (a final label matching any gold clause; all of them), real replies
    and the person-like oracle on the same questions, with paired intervals; reply statuses."""
    if not done:
        return {"n": 0}
    groups = [r["group"] for r in done]

    def col(key: str) -> np.ndarray:
        return np.array([r[key] for r in done], float)

    def ci(key: str) -> dict:
        return bootstrap_mean(col(key), groups, seed=seed).to_dict()

    statuses = Counter(r["answer"]["status"] for r in done)
    return {
        "n": len(done),
        "rows": sum(len(r["ids"]) for r in done),
        "groups": len(set(groups)),
        "always_act": ci("always_act"),
        "real_answers": ci("real_correct"),
        "oracle": ci("oracle_correct"),
        "real_minus_oracle": paired_difference(
            col("real_correct"), col("oracle_correct"), groups, seed=seed
        ).to_dict(),
        "all_clauses": {
            "always_act": ci("always_act_all"),
            "real_answers": ci("real_correct_all"),
            "oracle": ci("oracle_correct_all"),
        },
        "reply_status": dict(statuses.most_common()),
    }


def summarize_rows(rows: list[dict], seed: int) -> dict:
    """Accuracies (always-act, real, oracle), readable share and paired intervals."""
    if not rows:
        return {"n": 0}
    groups = [r["group"] for r in rows]
    col = {
        k: np.array([r[k] for r in rows], dtype=float)
        for k in ("always_act", "real_correct", "oracle_correct", "instruction_top1_correct")
    }
    ci = lambda v: bootstrap_mean(v, groups, seed=seed).to_dict()  # noqa: E731
    diff = lambda a, b: paired_difference(a, b, groups, seed=seed).to_dict()  # noqa: E731
    return {
        "n": len(rows),
        "groups": len(set(groups)),
        "readable_share": float(np.mean([r["real_value"] is not None for r in rows])),
        "wizard_typed_share": float(np.mean([r["question_source"] == "wizard" for r in rows])),
        "always_act": ci(col["always_act"]),
        "real_answers": ci(col["real_correct"]),
        "oracle": ci(col["oracle_correct"]),
        "real_minus_oracle": diff(col["real_correct"], col["oracle_correct"]),
        "real_minus_always_act": diff(col["real_correct"], col["always_act"]),
        "final_instruction_always_act": ci(col["instruction_top1_correct"]),
    }


def failure_examples(rows: list[dict], n: int = EXAMPLES) -> dict:
    """Replies the grammar could not read, and rows the oracle got right but the reply did not."""
    keep = (
        "id",
        "wizard_question",
        "question",
        "reply",
        "real_value",
        "oracle_value",
        "gold",
        "real_final",
    )
    pick = lambda rs: [{k: r[k] for k in keep} for r in rs[:n]]  # noqa: E731
    return {
        "unreadable": pick([r for r in rows if r["real_value"] is None]),
        "oracle_right_real_wrong": pick(
            [r for r in rows if r["oracle_correct"] and not r["real_correct"]]
        ),
    }


def evaluate_scout_answers(cfg, out_dir: str | Path, *, log=print) -> dict:
    """Run the real-answer evaluation (``cfg``: an :class:`~.evaluation.EvalConfig`) and write
    ``scout_episodes.jsonl`` and ``scout_answers.json``; returns the JSON object."""
    from asktoact.evaluation.evaluate import (
        MemoModel,
        _model_info,
        _typer,
        answer_source,
        make_answerer,
        oracle_info,
        score_rows,
    )
    from asktoact.grounding.models import load_model

    model, info = MemoModel(load_model(cfg.model)), _model_info(cfg.model)
    classes = [str(c) for c in model.classes_]
    splits = load_splits(cfg.data, seed=cfg.seed)
    rows = wizard_rows(splits)
    if not rows:
        raise ArtifactError(f"{cfg.data}: no rows where the wizard asked and the commander replied")
    typer = _typer(cfg, score_rows(model, splits["validation"]), classes, info)
    agent = AskToAct(policy=ThresholdPolicy(tau=1.0), typer=typer, mechanism=cfg.mechanism, k=cfg.k)
    log(f"{len(rows)} wizard rows ({cfg.mechanism}, {cfg.protocol} protocol)")
    oracle = make_answerer(cfg, classes)
    # One batch for every first command and final instruction (the memo serves run_one).
    model.predict_proba([r["first_command"] for r in rows] + [r["instruction"] for r in rows])
    done = [run_one(agent, model, classes, r, oracle) for r in rows]
    held = [r for r in done if r["split"] != "train"]
    by_exchange = [
        run_exchange(agent, model, classes, ex)
        for ex in exchanges([r for r in rows if r["split"] != "train"])
    ]
    from asktoact.evaluation.breakdowns import frames_index_for

    index = frames_index_for(cfg.exec_frames or cfg.frames or "")
    execution = {"n": 0, "note": "no frames index (--exec-frames or $ASKTOACT_FRAMES)"}
    if index is not None:
        from asktoact.evaluation.equivalence import ExecutionCache, default_cache_path

        with ExecutionCache(path=default_cache_path()) as cache:
            scored = exchange_execution(by_exchange, index, cache)
            log(f"exchange execution: {scored} of {len(by_exchange)} exchanges have a pose")
        execution = summarize_exchange_execution(by_exchange, cfg.seed)
    result = {
        "model": str(cfg.model),
        "model_name": info["model_name"],
        "data": str(cfg.data),
        "mechanism": cfg.mechanism,
        "protocol": cfg.protocol,
        "oracle": oracle_info(cfg),
        "answer_source": {"real": "scout", "compared_with": answer_source(cfg)},
        "summary": {
            "held_out": summarize_rows(held, cfg.seed),
            "all": summarize_rows(done, cfg.seed),
            "held_out_exchanges": summarize_exchanges(by_exchange, cfg.seed),
            "held_out_exchanges_execution": execution,
        },
        "failures": failure_examples(held),
    }
    out = Path(out_dir)
    write_jsonl(out / "scout_episodes.jsonl", done)
    write_jsonl(out / "scout_exchanges.jsonl", by_exchange)
    write_json(out / "scout_answers.json", result)
    return result
