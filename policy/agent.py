"""Algorithm 1 for one episode: decide (act or ask one question), then resolve to a final label.

The offline evaluation and the live episode runner both go through :class:`AskToAct`, so an
episode is decided the same way everywhere::

    agent = AskToAct(policy=ThresholdPolicy(tau=0.5), typer=QuestionTyper.load(None),
                     mechanism="prune", k=5)
    d = agent.decide(probs, classes, instruction)          # Decision
    if d.asked:
        answer = oracle_answer(d.question, gold)            # or a person's parsed answer
    final = agent.resolve(d, answer, rerun=lambda text: model_probs(text))   # Resolution

``policy.json`` (:func:`save_policy` / :func:`load_agent`) stores the fitted policy, the
mechanism, k and the question map, so the runner rebuilds the agent that ``ask-to-act eval``
selected.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from asktoact.errors import ArtifactError
from asktoact.grounding.models.base import TOP_K
from asktoact.io import write_json
from asktoact.policy import signals
from asktoact.policy.ask import AskDecision, Outcomes, Prediction, ThresholdPolicy
from asktoact.policy.calibration import Calibration
from asktoact.policy.choice import LABEL_SLOT, MAX_CHOICES, choice_question, chosen_label
from asktoact.policy.gain import SlotQuestion, best_question, slot_index
from asktoact.policy.gain import resolve as resolve_within
from asktoact.policy.mechanisms import DEFAULT_MECHANISM, MECHANISMS, Mechanism, clarified_text
from asktoact.policy.questions import Question, QuestionTyper
from asktoact.policy.registry import policy_from_dict

POLICY_FILE = "policy.json"
POLICY_SCHEMA = 2
"""2: any registered policy (policy/registry.py); 1: threshold and learned only (still read)."""
READABLE_SCHEMAS = (1, 2)


@dataclass(frozen=True)
class Decision:
    """What the agent decided for one episode before any answer."""

    instruction: str
    asked: bool
    margin: float
    entropy: float
    top1_prob: float
    length: int
    confidence: float  # the policy's confidence; the agent asked iff confidence < tau
    top_labels: tuple[str, ...]  # top-k labels, most probable first
    top_probs: tuple[float, ...]
    question: Question | None  # None when the agent acts at once
    classes: tuple[str, ...] = field(default=(), repr=False, compare=False)  # the label vocabulary
    stated: dict = field(default_factory=dict, compare=False)  # fill: slot values the command gave
    act: str | None = None  # the label to act on without asking (None: the top-1)
    pool: tuple[str, ...] = ()  # the labels the policy's own question is about (a set)
    slot_question: SlotQuestion | None = field(default=None, compare=False)  # its question
    probs: np.ndarray | None = field(default=None, repr=False, compare=False)  # what it read
    set_size: int | None = None  # the policy's set (merged by outcome), where it has one
    tau: float = float("nan")  # the policy's threshold on ``confidence`` (nan: it has none)
    # the model's own vocabulary (before the mechanism rewrote ``classes``): what a reply
    # grounded again is scored over (parts)
    vocabulary: tuple[str, ...] = field(default=(), repr=False, compare=False)

    def to_dict(self) -> dict:
        """JSON-ready form (for logs and recordings)."""
        d = {
            k: getattr(self, k)
            for k in (
                "instruction",
                "asked",
                "margin",
                "entropy",
                "top1_prob",
                "length",
                "confidence",
            )
        }
        d.update(
            top_labels=list(self.top_labels),
            top_probs=list(self.top_probs),
            question=self.question.to_dict() if self.question else None,
        )
        return d


@dataclass(frozen=True)
class Resolution:
    """The final label of an episode and how it was reached."""

    final: str
    changed: bool  # final differs from the top-1
    answer: str | None  # the answer used (None: not asked or no usable answer)
    clarified_instruction: str | None = None  # the rerun input, when one was run
    rerun_top_labels: tuple[str, ...] = field(default=())


@dataclass
class AskToAct:
    """The decision layer: an ask policy, a question typer, a mechanism and the top-k size."""

    policy: object = None  # ThresholdPolicy | LearnedPolicy; None means ThresholdPolicy(0.5)
    typer: QuestionTyper | None = None  # None means the rules only
    mechanism: str = DEFAULT_MECHANISM  # a name of MECHANISMS (policy/mechanisms.py)
    k: int = TOP_K  # candidates kept for pruning and reported as top-k
    # fill, live: the world's place names; a one-goto command naming one (or a near-miss of
    # one) has it written into the candidates. None offline (no world to name places).
    places: frozenset | None = field(default=None, compare=False)
    # How the policy reads the probabilities (policy/calibration.py); None: the raw softmax.
    calibration: Calibration | None = None
    # Ask about the members of a policy's set as a choice between labels ("Should I turn left
    # 90 degrees, or move forward 2 feet?") when there are 2 or 3 (the live loop's); else the
    # question that splits them best.
    choices: bool = field(default=False, compare=False)
    # Who answers: True when the answers come from the exact (or noisy) oracle, which says
    # "that part does not apply" (NO_VALUE) of a part the meant action lacks, so a question's
    # value may count that answer (the parts mechanism, policy/parts.py choose_part). False
    # (the default, and what load_agent rebuilds: never stored in policy.json) for a person:
    # the live loop, the SCOUT replies and the person-like oracle, who cannot say it. The
    # offline evaluation sets it from its answer source (asktoact/evaluation/evaluate.py).
    no_value_answers: bool = field(default=False, compare=False)

    def __post_init__(self):
        if self.policy is None:
            self.policy = ThresholdPolicy()
        if self.typer is None:
            self.typer = QuestionTyper()
        if self.mechanism not in MECHANISMS:
            raise ValueError(
                f"mechanism must be one of {tuple(MECHANISMS)}, got {self.mechanism!r}"
            )
        if int(self.k) < 1:
            raise ValueError("k must be at least 1")

    def decide(
        self,
        probs,
        classes: Sequence[str],
        instruction: str,
        *,
        force_ask: bool = False,
        outcomes: Outcomes | None = None,
    ) -> Decision:
        """Act or ask for one episode; ``force_ask`` asks whatever the policy says (used to
        measure what asking would do); ``outcomes``: where the top candidates leave the robot
        from the command-time pose (the simulator's; None without one)."""
        p = np.asarray(probs, dtype=np.float64).reshape(-1)
        if p.shape[0] != len(classes):
            raise ValueError(f"{p.shape[0]} probabilities for {len(classes)} classes")
        if self.calibration is not None:  # temperature scaling keeps the ranking, moves the margin
            p = self.calibration.apply(p[None, :])[0]
        # fill: the command's own values are written into the candidates first
        mech = self.mechanism_obj
        vocabulary = tuple(str(c) for c in classes)
        classes, p, stated = mech.prepare(p, classes, instruction, places=self.places, k=self.k)
        classes = tuple(str(c) for c in classes)
        idx = signals.top_k(p, self.k)
        d = self.policy.decide(Prediction(p, classes, instruction, outcomes))
        asked = bool(force_ask or d.ask)
        top_labels = tuple(classes[i] for i in idx)
        question, slot_q, pool = None, None, ()
        if asked and d.own_question and (d.members is None or len(d.members) > 1):
            question, slot_q, pool = self._own_question(p, classes, d, top_labels[0])
        if asked and question is None:
            question = mech.question(
                self.typer, p, classes, top_labels, stated, no_value=self.no_value_answers
            )
        act = classes[d.act] if d.act is not None and not asked else None
        return Decision(
            instruction=instruction,
            asked=asked,
            margin=float(signals.margin(p)),
            entropy=float(signals.entropy(p)),
            top1_prob=float(p[idx[0]]),
            length=signals.instruction_length(instruction),
            confidence=float(d.confidence),
            top_labels=top_labels,
            top_probs=tuple(float(p[i]) for i in idx),
            question=question,
            classes=classes,
            stated=stated,
            act=act,
            pool=pool,
            slot_question=slot_q,
            probs=p,
            set_size=None if d.members is None else len(d.members),
            tau=float(d.tau),
            vocabulary=vocabulary,
        )

    def _own_question(self, p: np.ndarray, classes: tuple, d: AskDecision, top: str) -> tuple:
        """(question, slot question, pool) of a policy that asks about its own members: the
        choice between them (``choices``, 2-3 members) or the slot that splits them best, the
        members weighted by their outcome's probability."""
        members = None if d.members is None else np.asarray(d.members, dtype=np.int64)
        pool = () if members is None else tuple(classes[i] for i in members)
        if self.choices and 2 <= len(pool) <= MAX_CHOICES:
            return choice_question(pool), None, pool
        weighted = p.copy()
        if members is not None and d.weights is not None:
            weighted[members] = np.asarray(d.weights, dtype=np.float64)
        slot_q = best_question(weighted, slot_index(classes, self.typer.protocol), members)
        return slot_q.question(pool[0] if pool else top), slot_q, pool

    @property
    def mechanism_obj(self) -> Mechanism:
        """The registered mechanism named by ``mechanism``."""
        return MECHANISMS[self.mechanism]

    def clarified_instruction(self, decision: Decision, answer: str | None) -> str | None:
        """The rerun input for an answer (:func:`~asktoact.policy.mechanisms.clarified_text`),
        or None when there is nothing to append."""
        return clarified_text(decision, answer)

    def resolve(
        self,
        decision: Decision,
        answer: str | None,
        rerun: Callable[[str], Sequence[float]] | None = None,
        *,
        slots: dict | None = None,
        command: str | None = None,
    ) -> Resolution:
        """The final label after the (at most one) answer.

        ``answer``: the slot value, ``NO_VALUE``, or None for no usable answer. For the rerun
        mechanism, ``rerun(text)`` returns the probabilities over the decision's classes for the
        clarified instruction; it is called at most once. ``slots``: every slot value a person's
        reply named ("left, 20 degrees"); only ``fill`` and ``parts`` use more than the asked one.
        ``command``: a command of its own the reply held, for a mechanism that grounds it again
        (``parts``: the reply, alone or with the first command).
        """
        top1 = decision.top_labels[0]
        q = decision.question
        if not decision.asked or q is None:
            final = decision.act or top1
            return Resolution(final, final != top1, None)
        if q.slot == LABEL_SLOT:  # a choice between labels: the chosen one
            final = chosen_label(q, answer, slots, decision.pool or decision.top_labels)
            return Resolution(final, final != top1, answer)
        if decision.slot_question is not None and self.mechanism == "prune":
            final = self._prune_within(decision, answer)  # the policy's own question, its pool
            return Resolution(final, final != top1, answer)
        r = self.mechanism_obj.resolve(
            decision, answer, slots=slots, rerun=rerun, k=self.k, command=command
        )
        changed = r.final != top1
        return Resolution(r.final, changed, answer, r.clarified_instruction, r.rerun_top_labels)

    def _prune_within(self, decision: Decision, answer: str | None) -> str:
        """The policy's own question pruned over its pool (the whole vocabulary without one)."""
        classes = decision.classes
        index = slot_index(classes, self.typer.protocol)
        position = {c: i for i, c in enumerate(classes)}
        members = [position[c] for c in decision.pool] if decision.pool else None
        final = resolve_within(decision.probs, decision.slot_question, answer, index, members)
        return classes[final]


def save_policy(out_dir: str | Path, agent: AskToAct, extra: dict | None = None) -> Path:
    """Write ``policy.json``: schema, the policy's entry (its name and fitted parameters),
    mechanism, k, question map and calibration."""
    path = Path(out_dir) / POLICY_FILE
    obj = {
        "schema": POLICY_SCHEMA,
        "policy": agent.policy.to_dict(),
        "mechanism": agent.mechanism,
        "k": int(agent.k),
        "question_map": agent.typer.to_dict(),
        "calibration": (agent.calibration or Calibration()).to_dict(),
    }
    obj.update(extra or {})
    write_json(path, obj)
    return path


def load_agent(path: str | Path) -> AskToAct:
    """Rebuild the agent from a ``policy.json`` file (or the folder holding one)."""
    path = Path(path)
    if path.is_dir():
        path = path / POLICY_FILE
    try:
        obj = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise ArtifactError(f"cannot read policy file {path}: {exc}") from None
    if not isinstance(obj, dict) or obj.get("schema") not in READABLE_SCHEMAS:
        schema = obj.get("schema") if isinstance(obj, dict) else None
        raise ArtifactError(
            f"{path} is not a policy file this version reads (schema {schema!r:.20}"
            f"; readable: {', '.join(map(str, READABLE_SCHEMAS))})"
        )
    if "policy" not in obj:
        raise ArtifactError(f"malformed policy file {path}: no 'policy' entry")
    policy = policy_from_dict(obj["policy"], source=str(path))
    try:
        return AskToAct(
            policy=policy,
            typer=QuestionTyper.from_dict(obj["question_map"]),
            mechanism=obj["mechanism"],
            k=int(obj["k"]),
            calibration=Calibration.from_dict(obj.get("calibration")),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise ArtifactError(f"malformed policy file {path}: {exc}") from None
