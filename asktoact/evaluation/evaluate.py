"""The offline Ask-to-Act evaluation: load a model, run it on validation and test, select the
operating point on validation, report it once on test, and write the report files.

Named steps: :func:`score_rows` (the model's probabilities), :func:`counterfactual` (what one
question would do for every row, through :class:`~asktoact.policy.AskToAct`),
:func:`~asktoact.evaluation.policy_fit.fit_policy` (the registry's policy fitted on
validation), :func:`run_episodes` (the test episodes, through the same agent) and
:func:`evaluate` (all of it, writing ``episodes.jsonl``, ``metrics.json``, ``policy.json``,
``tables.md`` and ``fig2.png``).
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from asktoact.episodes.record import EPISODES_FILE, EpisodeRecord, write_episodes
from asktoact.errors import ArtifactError
from asktoact.evaluation.distributions import write_distributions
from asktoact.evaluation.metrics import ambiguity_at_k, detection_scores, summarize
from asktoact.evaluation.operating import edge_flag, operating_points, outcome_strings
from asktoact.evaluation.policy_fit import (
    TAU_POLICIES,
    fit_policy,
    policy_grid,
    split_outcomes,
    train_counts,
)
from asktoact.evaluation.report import write_fig2, write_tables
from asktoact.grounding.data import DEFAULT_SEED, SPLITS, load_splits, require_rows
from asktoact.grounding.models.base import TOP_K
from asktoact.grounding.observations import observation_key, observe_splits, row_images
from asktoact.io import write_json
from asktoact.policy import AskToAct, QuestionTyper, ThresholdPolicy, oracle_answer, save_policy
from asktoact.policy.ask import (
    DEFAULT_LAMBDA,
    TAU_GRID,
    LearnedPolicy,
    Validation,
    ask_helps,
    sweep,
)
from asktoact.policy.calibration import CALIBRATIONS, Calibration, gold_index
from asktoact.policy.mechanisms import DEFAULT_MECHANISM, MECHANISMS
from asktoact.policy.oracle import NoisyOracle, slot_values
from asktoact.policy.questions import PAPER, PROTOCOLS
from asktoact.policy.registry import ASK_POLICIES, NEEDS_OUTCOMES, policy_help
from asktoact.policy.reject import fit_and_report
from asktoact.policy.signals import feature_matrix

METRICS_FILE = "metrics.json"
NO_AUG_NOTE = (
    "append-and-rerun on a model trained without clarification augmentation: the paper "
    "(VI-A) finds such a model ignores the appended text; train with --clar-aug 0.55"
)


@dataclass
class EvalConfig:
    """Settings of one ``ask-to-act eval`` run."""

    model: str  # model folder
    data: str = field(default="embedded", metadata={"help": "a dataset folder, or 'embedded'"})
    split: str = field(
        default="test", metadata={"help": "the split reported once (validation selects tau)"}
    )
    mechanism: str = field(  # a name of MECHANISMS (policy/mechanisms.py)
        default=DEFAULT_MECHANISM,
        metadata={
            "help": "what the answer does: prune the top-k, rerun the classifier, or fill the slot"
        },
    )
    policy: str = field(  # a name of the ask-policy registry (policy/registry.py)
        default="threshold",
        metadata={
            "help": "the ask policy, fitted on validation (margin and learned: tau by J): "
            "one of {choices}"
        },
    )
    alpha: float = field(
        default=0.1,
        metadata={
            "help": "conformal policies: miscoverage (sets hold the gold with P >= 1 - "
            "alpha); execution-priced: the risk level of acting in the wrong place"
        },
    )
    frames: str | None = field(
        default=None,
        metadata={
            "help": "frames folder of `ask-to-act data frames`: command-time poses, from "
            "which the simulator executes each row's top-k (needed by execution-priced)"
        },
    )
    lam: float = field(
        default=DEFAULT_LAMBDA, metadata={"help": "interaction penalty in J = Acc - lambda * Q/E"}
    )
    k: int = field(
        default=TOP_K, metadata={"help": "top-k candidates (pruning and the @k metrics)"}
    )
    question_map: str | None = field(
        default=None,
        metadata={"help": "reuse the question map of a policy.json; none: mine it on validation"},
    )
    min_pair_count: int = 2  # a (top-1, top-2) pair needs this many validation rows to be mined
    folds: int = 5  # cross-validation folds for the learned policy's threshold selection
    seed: int = field(
        default=DEFAULT_SEED,
        metadata={"help": "seed of the embedded splits and the learned policy's fit and folds"},
    )
    protocol: str = field(
        default=PAPER,
        metadata={
            "help": "paper: the paper's six question types, a target only as a closed "
            "choice; open-target: target as an open slot (our extension)"
        },
    )
    epsilon: float = field(default=0.0, metadata={"help": "noisy oracle: P(wrong answer)"})
    delta: float = field(default=0.0, metadata={"help": "noisy oracle: P(no answer)"})
    # per episode id, so settings pair up
    noise_seed: int = field(default=0, metadata={"help": "noisy oracle seed"})
    calibration: str = field(
        default="raw",
        metadata={
            "help": "what the ask policy reads: the raw softmax, or temperature-scaled "
            "probabilities (T fitted on validation NLL; recorded in policy.json)"
        },
    )
    exec_frames: str = field(
        default="",
        metadata={
            "help": "frames folder (`data frames`) whose command-time poses score execution-"
            "equivalent accuracy; default --frames, else $ASKTOACT_FRAMES; 'none' to skip"
        },
    )

    def __post_init__(self):
        if self.calibration not in CALIBRATIONS:
            raise ArtifactError(
                f"unknown calibration {self.calibration!r}; choose {' or '.join(CALIBRATIONS)}"
            )
        if self.mechanism not in MECHANISMS:
            raise ArtifactError(
                f"unknown mechanism {self.mechanism!r}; choose {' or '.join(MECHANISMS)}"
            )
        if self.policy not in ASK_POLICIES:
            raise ArtifactError(f"unknown policy {self.policy!r}; choose one of {policy_help()}")
        if not 0 < self.alpha < 1:
            raise ArtifactError(f"alpha must lie in (0, 1), got {self.alpha}")
        if self.policy in NEEDS_OUTCOMES and not self.frames:
            raise ArtifactError(
                f"the {self.policy} policy needs --frames DIR (command-time "
                "poses, `ask-to-act data frames`) to execute the candidates"
            )
        if self.split not in SPLITS or self.split == "validation":
            raise ArtifactError("--split must be train or test (validation selects tau)")
        if self.protocol not in PROTOCOLS:
            raise ArtifactError(
                f"unknown protocol {self.protocol!r}; choose {' or '.join(PROTOCOLS)}"
            )
        if not (0 <= self.epsilon <= 1 and 0 <= self.delta <= 1 and self.epsilon + self.delta <= 1):
            raise ArtifactError("epsilon and delta must lie in [0, 1] with epsilon + delta <= 1")
        if self.lam < 0 or self.k < 1 or self.min_pair_count < 1 or self.folds < 2:
            raise ArtifactError(
                "lambda >= 0, k >= 1, min pair count >= 1 and folds >= 2 are required"
            )


@dataclass
class Scored:
    """A split's rows with the model's probabilities."""

    rows: list[dict]
    probs: np.ndarray

    @property
    def instructions(self) -> list[str]:
        """Instructions of the rows."""
        return [r["instruction"] for r in self.rows]

    @property
    def golds(self) -> list[str]:
        """Gold labels of the rows."""
        return [r["label"] for r in self.rows]


class MemoModel:
    """A model whose probabilities are computed once per distinct text within one evaluation
    (validation and test are scored once; the reruns of the forced and the real episodes
    overlap)."""

    def __init__(self, model):
        self.model = model
        self.classes_ = list(model.classes_)
        self._memo: dict[tuple, np.ndarray] = {}

    def predict_proba(self, instructions, images=None) -> np.ndarray:
        """Raw softmax probabilities, one batch for the (text, observation) pairs not seen
        before; a multimodal model's observation is part of the key (issue 13)."""
        texts = [str(t) for t in instructions]
        obs = list(images) if images is not None else [None] * len(texts)
        keys = [(t, observation_key(o)) for t, o in zip(texts, obs, strict=True)]
        missing = list({k: i for i, k in enumerate(keys) if k not in self._memo}.values())
        if missing:
            imgs = [obs[i] for i in missing] if images is not None else None
            probs = self.model.predict_proba([texts[i] for i in missing], images=imgs)
            probs = np.asarray(probs, dtype=np.float64)
            self._memo.update(zip([keys[i] for i in missing], probs, strict=True))
        if not texts:
            return np.zeros((0, len(self.classes_)))
        return np.stack([self._memo[k] for k in keys])


def score_rows(model, rows: list[dict]) -> Scored:
    """The model's raw softmax probabilities for each row's instruction."""
    if not rows:
        raise ArtifactError("the split to evaluate has no rows")
    probs = model.predict_proba([r["instruction"] for r in rows], images=row_images(rows))
    return Scored(rows, np.asarray(probs, dtype=np.float64))


def _rerun_table(model, texts: list[str], images=None) -> dict[tuple, np.ndarray]:
    """Probabilities for each distinct (clarified instruction, observation), in one batch."""
    obs = list(images) if images is not None else [None] * len(texts)
    unique = {(t, observation_key(o)): (t, o) for t, o in zip(texts, obs, strict=True)}
    if not unique:
        return {}
    pairs = list(unique.values())
    imgs = [o for _, o in pairs] if images is not None else None
    probs = np.asarray(model.predict_proba([t for t, _ in pairs], images=imgs), dtype=np.float64)
    return dict(zip(unique, probs, strict=True))


def make_answerer(cfg: EvalConfig, classes):
    """The answer of each asked episode: ``answer(decision, row)`` -> slot value or None. The
    exact oracle, or the :class:`~asktoact.policy.oracle.NoisyOracle` when epsilon or delta > 0."""
    if not cfg.epsilon and not cfg.delta:
        return lambda d, row: oracle_answer(d.question, row["label"])
    noisy = NoisyOracle(cfg.epsilon, cfg.delta, cfg.noise_seed, slot_values(classes))
    return lambda d, row: noisy.answer(d.question, row["label"], str(row["id"]))


def resolve_all(agent: AskToAct, model, scored: Scored, decisions: list, answer=None) -> list:
    """Answers (``answer(decision, row)``; default the exact oracle) and resolutions for
    decisions; reruns are batched, then looked up."""
    answer = answer or (lambda d, row: oracle_answer(d.question, row["label"]))
    answers = [
        answer(d, row) if d.asked else None for d, row in zip(decisions, scored.rows, strict=True)
    ]
    texts = []
    if agent.mechanism_obj.reruns:
        texts = [agent.clarified_instruction(d, a) for d, a in zip(decisions, answers, strict=True)]
    obs = row_images(scored.rows) or [None] * len(scored.rows)
    asked = [(t, o) for t, o in zip(texts, obs, strict=False) if t]  # texts: [] unless rerun
    table = _rerun_table(model, [t for t, _ in asked], [o for _, o in asked])
    keys = [observation_key(o) for o in obs]
    return [
        agent.resolve(d, a, rerun=lambda t, k=k: table[(t, k)])
        for d, a, k in zip(decisions, answers, keys, strict=True)
    ]


def counterfactual(
    agent: AskToAct, model, scored: Scored, classes, answer=None
) -> tuple[np.ndarray, np.ndarray]:
    """(correct now, correct if asked) for every row: the agent forced to ask one question."""
    decisions = [
        agent.decide(p, classes, t, force_ask=True)
        for p, t in zip(scored.probs, scored.instructions, strict=True)
    ]
    finals = [r.final for r in resolve_all(agent, model, scored, decisions, answer)]
    golds = scored.golds
    now = np.array([d.top_labels[0] == g for d, g in zip(decisions, golds, strict=True)])
    asked = np.array([f == g for f, g in zip(finals, golds, strict=True)])
    return now, asked


def run_episodes(
    agent: AskToAct,
    model,
    scored: Scored,
    classes,
    answer=None,
    source: str = "oracle",
    outcomes=None,
) -> list[EpisodeRecord]:
    """The reported episodes, each decided and resolved by the agent (one code path);
    ``source`` names where the answers came from (oracle, noisy-oracle, scout); ``outcomes``:
    per row, where the candidates leave the robot (the execution-priced policy's)."""
    outs = outcomes or [None] * len(scored.rows)
    decisions = [
        agent.decide(p, classes, t, outcomes=o)
        for p, t, o in zip(scored.probs, scored.instructions, outs, strict=True)
    ]
    out = []
    resolutions = resolve_all(agent, model, scored, decisions, answer)
    for i, (row, d, res) in enumerate(zip(scored.rows, decisions, resolutions, strict=True)):
        out.append(
            EpisodeRecord(
                id=row["id"],
                index=i,
                instruction=row["instruction"],
                gold_label=row["label"],
                top_labels=list(d.top_labels),
                top_probs=[round(p, 6) for p in d.top_probs],
                margin=d.margin,
                entropy=d.entropy,
                confidence=d.confidence,
                tau=d.tau,
                asked=d.asked,
                question=d.question.to_dict() if d.question else None,
                answer_text=res.answer,
                answer_value=res.answer,
                final_label=res.final,
                correct=res.final == row["label"],
                protocol=agent.typer.protocol,
                answer_source=source if d.asked else None,
            )
        )
    return out


def _model_info(model_dir: str) -> dict:
    """Name, kind, modality and clarification-augmentation setting of a model folder."""
    manifest = json.loads((Path(model_dir) / "model.json").read_text(encoding="utf-8"))
    path = Path(model_dir) / "metrics.json"
    settings = (
        json.loads(path.read_text(encoding="utf-8")).get("settings", {}) if path.is_file() else {}
    )
    config = settings.get("config") if isinstance(settings.get("config"), dict) else {}
    kind = manifest.get("kind", "model")
    name = kind
    if kind == "transformer":
        name += ":" + (Path(str(config.get("text_model") or "")).name or "all-MiniLM-L6-v2")
        name += f" {config['epochs']}ep" if config.get("epochs") else ""
        name += " frozen encoder" if config.get("freeze_encoder") else ""
    # Models trained before protocols existed appended every slot: open-target augmentation.
    aug_protocol = (
        settings.get("clar_aug_protocol", "open-target") if settings.get("clar_aug") else None
    )
    if manifest.get("inputs"):  # multimodal kinds (issue 13): what the model reads
        enc = (manifest.get("image_encoder") or {}).get("spec", "none")
        name += f" [{manifest['inputs']}" + (f", encoder {enc}]" if enc != "none" else "]")
        name += " frozen text" if config.get("freeze_text") else ""
    if settings.get("clar_aug"):
        name += f"+clar-aug {settings['clar_aug']} ({aug_protocol})"
    return {
        "model_name": name,
        "model_kind": kind,
        "clar_aug": settings.get("clar_aug"),
        "clar_aug_protocol": aug_protocol,
        "modality": manifest.get("modality", "text"),
    }


def _typer(cfg: EvalConfig, val: Scored, classes, info: dict) -> QuestionTyper:
    if cfg.question_map:
        typer = QuestionTyper.load(cfg.question_map)
        if typer.protocol != cfg.protocol:
            raise ArtifactError(
                f"{cfg.question_map}: a {typer.protocol} question map; this run "
                f"uses the {cfg.protocol} protocol"
            )
        return typer
    from asktoact.policy.signals import top_k

    rankings = [[classes[i] for i in idx] for idx in top_k(val.probs, cfg.k)]
    return QuestionTyper.mine(
        rankings,
        val.golds,
        min_count=cfg.min_pair_count,
        source=f"mined on validation from {info['model_name']}",
        protocol=cfg.protocol,
    )


def _code_version() -> str | None:
    """The git commit of the code that produced the numbers (None outside a checkout)."""
    import subprocess

    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def answer_source(cfg: EvalConfig) -> str:
    """Where the answers come from: ``oracle`` (exact) or ``noisy-oracle``."""
    return "noisy-oracle" if cfg.epsilon or cfg.delta else "oracle"


NO_VALUE_SOURCES = ("oracle", "noisy-oracle")
"""The answer sources that say "that part does not apply" (NO_VALUE) of a part the gold label
lacks: both oracles read the gold label (policy/oracle.py); a person, the SCOUT replies
(``--answers scout``) and the person-like oracle beside them do not."""


def says_no_value(cfg: EvalConfig) -> bool:
    """Whether this evaluation's answers can be "that part does not apply": the agents it
    builds take it as :attr:`~asktoact.policy.agent.AskToAct.no_value_answers`, so the parts
    mechanism values a question for the answerer that will answer it (policy/parts.py)."""
    return answer_source(cfg) in NO_VALUE_SOURCES


def eval_agent(cfg: EvalConfig, typer, policy) -> AskToAct:
    """The agent an evaluation runs: ``policy`` with the run's typer, mechanism and top-k, and
    its questions valued for the answerer that will answer them (:func:`says_no_value`)."""
    return AskToAct(
        policy=policy,
        typer=typer,
        mechanism=cfg.mechanism,
        k=cfg.k,
        no_value_answers=says_no_value(cfg),
    )


def oracle_info(cfg: EvalConfig) -> dict:
    """The oracle's description for ``metrics.json`` and the tables."""
    return {
        "source": answer_source(cfg),
        "epsilon": cfg.epsilon,
        "delta": cfg.delta,
        "seed": cfg.noise_seed,
    }


def _notes(cfg: EvalConfig, info: dict, typer: QuestionTyper) -> list[str]:
    notes = []
    aug = info.get("clar_aug_protocol") or ("open-target" if info.get("clar_aug") else None)
    if info.get("clar_aug") and aug != cfg.protocol:
        notes.append(
            f"{info['model_name']}: clarification augmentation used the {aug} slots, "
            f"the questions the {cfg.protocol} protocol's"
        )
    if MECHANISMS[cfg.mechanism].reruns and not info.get("clar_aug"):
        notes.append(f"{info['model_name']}: {NO_AUG_NOTE}")
    if info.get("model_kind") != "tfidf" and not cfg.question_map:
        notes.append(
            f"{info['model_name']}: question map {typer.source} (the paper mines it from "
            "the TF-IDF baseline; pass --question-map to reuse that one)"
        )
    return notes


def evaluate(cfg: EvalConfig, out_dir: str | Path, *, log=print) -> dict:
    """Run the whole evaluation and write the report files into ``out_dir``; returns metrics."""
    from asktoact.grounding.models import load_model

    out = Path(out_dir)
    model, info = MemoModel(load_model(cfg.model)), _model_info(cfg.model)
    classes = [str(c) for c in model.classes_]
    splits = observe_splits(model, load_splits(cfg.data, seed=cfg.seed), log=log)
    for name in ("validation", cfg.split):  # an empty split: a clear error, not "0 rows, 0.0%"
        require_rows(splits[name], cfg.data, name)
    log(
        f"scoring {len(splits['validation'])} validation and {len(splits[cfg.split])} {cfg.split} rows"
    )
    val, test = score_rows(model, splits["validation"]), score_rows(model, splits[cfg.split])
    reject, reject_metrics = fit_and_report(model, splits["train"], val, test)  # raw softmax
    typer = _typer(cfg, val, classes, info)
    probe = eval_agent(cfg, typer, ThresholdPolicy(tau=0.0))
    answer, source = make_answerer(cfg, classes), answer_source(cfg)
    now, if_asked = counterfactual(probe, model, val, classes, answer)
    write_distributions(
        out,
        model,
        classes,
        {
            "validation": (val, (now, if_asked)),
            "test": (test, counterfactual(probe, model, test, classes, answer)),
        },
        cfg.mechanism,
        train_labels=[r["label"] for r in splits["train"]],
    )
    calib = Calibration.fit(cfg.calibration, val.probs, gold_index(val.golds, classes))
    # The ranking (top-k, question, pruning) is the same under temperature scaling; the policy
    # reads the calibrated probabilities, and the saved agent applies the same scaling itself.
    val, test = Scored(val.rows, calib.apply(val.probs)), Scored(test.rows, calib.apply(test.probs))
    outcomes = split_outcomes(cfg, out, {"validation": val, "test": test}, classes, log)
    validation = Validation(
        val.probs,
        classes,
        val.golds,
        val.instructions,
        now,
        if_asked,
        train_counts=train_counts(splits["train"], classes),
        groups=tuple(str(r.get("file_name") or r["id"]) for r in val.rows),
        outcomes=outcomes and outcomes["validation"],
        lam=cfg.lam,
        seed=cfg.seed,
        protocol=cfg.protocol,
        folds=cfg.folds,
    )
    policy, points, best = fit_policy(cfg, validation)
    agent = eval_agent(cfg, typer, policy)
    episodes = run_episodes(
        agent, model, test, classes, answer, source, outcomes and outcomes["test"]
    )
    # the policy's confidence on validation, as it decides: the matched operating points' tau
    val_conf = np.array(
        [
            agent.decide(p, classes, t).confidence
            for p, t in zip(val.probs, val.instructions, strict=True)
        ]
    )
    metrics = _test_metrics(cfg, agent, model, test, classes, episodes, val_conf)
    metrics["breakdowns"] = breakdowns(cfg, episodes, splits["train"], log)
    metrics.update(info)
    metrics.update(
        {
            "tau": best["tau"],
            "no_value_answers": agent.no_value_answers,  # questions valued for the oracle
            "policy": cfg.policy,
            "mechanism": cfg.mechanism,
            "lambda": cfg.lam,
            "k": cfg.k,
            "model": str(cfg.model),
            "data": str(cfg.data),
            "split": cfg.split,
            "seed": cfg.seed,
            "protocol": cfg.protocol,
            "oracle": oracle_info(cfg),
            "tau_grid": list(TAU_GRID),
            "tau_at_grid_edge": edge_flag(best["tau"], TAU_GRID)
            if cfg.policy in TAU_POLICIES
            else None,
            "alpha": cfg.alpha if hasattr(policy, "alpha") else None,
            "frames": cfg.frames,
            "calibration": calib.to_dict(),
            "validation": {
                "n": len(val.rows),
                "selected": best,
                "always_act_accuracy": float(now.mean()),
                "ask_all_accuracy": float(if_asked.mean()),
                "ask_helps_rate": float(ask_helps(now, if_asked).mean()),
            },
            "sweep": points,
            "question_map_source": typer.source,
            "question_map_pairs": len(typer.pair_types),
            "code_version": _code_version(),
            "notes": _notes(cfg, info, typer),
            "reject": reject_metrics,
        }
    )
    write_episodes(out / EPISODES_FILE, episodes)
    reject.save(out)  # reject.json: the live loop's reject option, beside policy.json
    write_json(out / METRICS_FILE, metrics)
    save_policy(
        out,
        replace(agent, calibration=calib),
        {"model": str(cfg.model), "lambda": cfg.lam, "selected": best},
    )
    write_tables(out / "tables.md", [metrics])
    write_fig2(out / "fig2.png", [metrics])
    return metrics


def breakdowns(
    cfg: EvalConfig, episodes: list[EpisodeRecord], train_rows: list[dict], log=print
) -> dict:
    """Accuracy by the gold label's train frequency, on goto rows and by execution (issue 22;
    :mod:`asktoact.evaluation.breakdowns`); execution needs a frames index (``exec_frames``)."""
    from asktoact.evaluation.breakdowns import (
        accuracy_breakdowns,
        execution_equivalence,
        format_breakdowns,
        frames_index_for,
    )

    index, equivalent = frames_index_for(cfg.exec_frames or cfg.frames or ""), None
    if index is not None:
        from asktoact.evaluation.equivalence import ExecutionCache, default_cache_path

        with ExecutionCache(path=default_cache_path()) as cache:
            equivalent = execution_equivalence(episodes, index, cache)
            log(f"execution equivalence: {cache.executed} new executions")
    out = accuracy_breakdowns(episodes, [r["label"] for r in train_rows], equivalent)
    source = cfg.exec_frames or cfg.frames or "$ASKTOACT_FRAMES"
    out["exec_pose_source"] = None if index is None else source
    log(format_breakdowns(out))
    return out


def _test_metrics(
    cfg: EvalConfig, agent: AskToAct, model, test: Scored, classes, episodes, val_confidence=None
) -> dict:
    """Test metrics of the episodes, the test sweep for Fig. 2, the operating points matched on
    validation (``val_confidence``) and the learned score's AUCs."""
    metrics = summarize(
        correct=np.array([e.correct for e in episodes]),
        correct_now=np.array([e.top1 == e.gold_label for e in episodes]),
        asked=np.array([e.asked for e in episodes]),
        top_labels=[e.top_labels for e in episodes],
        golds=test.golds,
        margins=np.array([e.margin for e in episodes]),
    )
    now, if_asked = counterfactual(agent, model, test, classes, make_answerer(cfg, classes))
    features = feature_matrix(test.probs, test.instructions)
    confidence = np.array([e.confidence for e in episodes])  # the policy's, as it decided
    metrics["test_sweep"] = sweep(
        confidence, now, if_asked, lam=cfg.lam, grid=policy_grid(cfg.policy, confidence)
    )
    groups = [str(r.get("file_name") or r["id"]) for r in test.rows]
    points, outcomes = operating_points(
        confidence=confidence,
        correct_now=now,
        correct_if_asked=if_asked,
        selected_correct=[e.correct for e in episodes],
        groups=groups,
        seed=cfg.seed,
        val_confidence=val_confidence,
    )
    metrics["operating_points"] = points
    metrics["per_episode"] = {
        "ids": [str(r["id"]) for r in test.rows],
        "groups": groups,
        "outcomes": outcome_strings(outcomes),
    }
    types = Counter(e.question["type"] for e in episodes if e.asked)
    metrics["question_types"] = dict(types.most_common())
    metrics["learned_auroc"] = metrics["learned_auprc"] = None
    if isinstance(agent.policy, LearnedPolicy):
        ambig = ambiguity_at_k([e.top_labels for e in episodes], test.golds)
        auroc, auprc = detection_scores(ambig, agent.policy.help_probability(features))
        metrics.update(learned_auroc=auroc, learned_auprc=auprc)
    return metrics


def report(run_dirs: list[str | Path], out_dir: str | Path) -> Path:
    """Combine the ``metrics.json`` of several eval runs into one ``tables.md`` and ``fig2.png``."""
    settings = []
    for run in run_dirs:
        path = Path(run) / METRICS_FILE
        try:
            settings.append(json.loads(path.read_text(encoding="utf-8")))
        except (OSError, json.JSONDecodeError) as exc:
            raise ArtifactError(f"cannot read {path}: {exc}") from None
    out = Path(out_dir)
    write_tables(out / "tables.md", settings)
    write_fig2(out / "fig2.png", settings)
    return out
