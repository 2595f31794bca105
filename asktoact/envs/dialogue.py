"""``AskToAct/Dialogue-v0``: learn when to ask, priced by what the robot physically does.

One episode is one corpus row (the embedded data's training split by default). The observation
holds the command, the grounding model's top-k candidate labels with their probabilities, the
margin (top-1 minus top-2), the top value's probability of every part (clause 0 and the whole
command, marginalised through the grammar: :func:`asktoact.grounding.parts.parts_from_labels`;
the full per-part distributions are in ``info["parts"]``), how many questions were asked, the
last answer and the command-time front frame.

Actions (``Discrete(top_k + len(question_types))``): ``k < top_k`` acts on candidate k, which
ends the episode; ``top_k + t`` asks question type t about the leading pair (the paper
protocol's six types by default). The answer comes from the oracle, a noisy oracle (wrong with
probability ``epsilon``, none with ``delta``) or the commander's real reply (``answers="real"``:
only rows where the wizard asked, starting from the first command; like ``eval --answers
scout``); it is shown in the next observation and prunes the candidates to those that agree
with it (the prune mechanism; acting on candidate 0 after an ask is Ask-to-Act with prune).
After ``max_questions`` questions an ask acts on candidate 0 instead.

Reward: strict execution success (``asktoact.evaluation.execution.strict_match``: the chosen
label executed from the command-time pose ends where the gold label's execution ends, with the
same status class, motion and photo poses) minus ``ask_cost`` (lambda) per question, charged
when it is asked. Executions are cached per (row, label) (:mod:`asktoact.envs.episodes`).
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from asktoact.envs.text import MAX_LABEL, MAX_TEXT, fit_text, text_space
from asktoact.errors import AskToActError

ANSWERS = ("oracle", "noisy", "real")
PART_NAMES = ("kind", "direction", "amount", "unit", "heading", "mode", "target", "photo",
              "clauses")  # fmt: skip
"""The parts whose top-value probability the observation holds (clause 0, then the command)."""


@dataclass
class DialogueConfig:
    """Settings of ``Dialogue-v0``."""

    data: str = "embedded"  # a dataset folder (ask-to-act data build) or "embedded"
    split: str = "train"  # train | validation | test
    model: str = ""  # a trained model folder; "" = the demo's TF-IDF on the embedded data
    frames: str = ""  # a frames folder (poses and frames); needed for corpus data
    poses: str = "reenact"  # reenact: command-time poses; start: every row at the world's start
    top_k: int = 5  # candidates in the observation
    protocol: str = "paper"  # question types: paper (six) or open-target (seven)
    answers: str = "oracle"  # oracle | noisy | real
    epsilon: float = 0.1  # noisy: wrong answer probability
    delta: float = 0.0  # noisy: no answer probability
    ask_cost: float = 0.02  # lambda: reward charged per question
    max_questions: int = 1  # the paper asks at most one question
    frame_size: int = 64  # the command-time frame in the observation (px); 0 = no frame
    limit: int = 0  # play only the first N rows of the split (0 = all)
    seed: int = 42  # splits of the embedded data, the noisy oracle, re-enactment
    # info["outcomes"]: the candidates grouped by where they leave the robot from the episode's
    # command-time pose (the live loop's OutcomeProbe; k executions a row, cached), what the
    # execution-priced policy prices with
    outcomes: bool = False

    def __post_init__(self) -> None:
        if self.split not in ("train", "validation", "test"):
            raise ValueError(f"split must be train, validation or test, not {self.split!r}")
        if self.answers not in ANSWERS:
            raise ValueError(f"answers must be one of {', '.join(ANSWERS)}")
        if self.top_k < 2 or self.max_questions < 0 or self.limit < 0:
            raise ValueError("top_k must be >= 2, max_questions and limit >= 0")
        if self.frame_size and self.frame_size < 16:
            raise ValueError("frame_size must be 0 or at least 16")
        if self.ask_cost < 0:
            raise ValueError("ask_cost must be >= 0")
        if self.poses not in ("reenact", "start"):
            raise ValueError("poses must be 'reenact' or 'start'")


def _model(folder: str):
    if folder:
        from asktoact.grounding.models import load_model

        return load_model(folder)
    from asktoact.episodes.demo import demo_model

    return demo_model(log=lambda _line: None)


class DialogueEnv(gym.Env):
    """One command, its candidates, and the choice to act or ask (module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}

    def __init__(self, render_mode: str | None = None, classifier=None, **settings):
        """``settings`` are :class:`DialogueConfig` fields; ``classifier`` a fitted model object
        (instead of the ``model`` folder)."""
        from asktoact.evaluation.execution import ExecEvalConfig
        from asktoact.grounding.data import load_splits
        from asktoact.policy.oracle import NoisyOracle, slot_values
        from asktoact.policy.questions import PROTOCOL_TYPES, check_protocol

        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', not {render_mode!r}")
        self.render_mode = render_mode
        self.config = cfg = DialogueConfig(**settings)
        self.qtypes = PROTOCOL_TYPES[check_protocol(cfg.protocol)]
        splits = load_splits(cfg.data, seed=cfg.seed)
        if str(cfg.data) != "embedded" and not cfg.frames and cfg.poses == "reenact":
            raise AskToActError("Dialogue-v0 on corpus data needs frames= (ask-to-act data frames)")
        rows = list(splits[cfg.split])
        if cfg.answers == "real":
            rows = [r for r in rows if r.get("wizard_asked") and r.get("commander_answer")]
        rows = rows[: cfg.limit] if cfg.limit else rows
        commands = [self._command_of(r) for r in rows]
        self.model = classifier if classifier is not None else _model(cfg.model)
        from asktoact.envs.episodes import RowTable

        every = [r for split in splits.values() for r in split]
        self.table = RowTable(
            rows,
            self.model,
            cfg.top_k,
            commands=commands,
            all_rows=every,
            frames_dir=cfg.frames or None,
            frame_size=cfg.frame_size,
            seed=cfg.seed,
            start_poses=cfg.poses == "start",
        )
        self.exec_config = ExecEvalConfig()
        self.noisy = NoisyOracle(
            epsilon=cfg.epsilon,
            delta=cfg.delta,
            seed=cfg.seed,
            vocabulary=slot_values(self.model.classes_),
        )
        self.observation_space = self._space()
        self.action_space = spaces.Discrete(cfg.top_k + len(self.qtypes))
        self._i = 0
        self._cands: list[str] = []
        self._probs = np.zeros(cfg.top_k)
        self._asked: list[dict] = []
        self._answer = ""
        self._parts_cache: dict[tuple, tuple[np.ndarray, object]] = {}
        self._questions: dict[tuple, object] = {}
        self._answers: dict[tuple, tuple[str | None, str]] = {}
        self._probe = None  # OutcomeProbe, made on the first info["outcomes"]

    def _command_of(self, row: dict) -> str:
        if self.config.answers == "real":
            return str(row.get("first_command") or row["instruction"])
        return str(row["instruction"])

    def _space(self) -> spaces.Dict:
        k = self.config.top_k
        unit = spaces.Box(0.0, 1.0, shape=(k,), dtype=np.float32)
        obs = {
            "command": text_space(MAX_TEXT),
            "labels": spaces.Tuple([text_space(MAX_LABEL) for _ in range(k)]),
            "probs": unit,
            "margin": spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32),
            "parts": spaces.Box(0.0, 1.0, shape=(len(PART_NAMES),), dtype=np.float32),
            "questions": spaces.Discrete(self.config.max_questions + 1),
            "answer": text_space(MAX_TEXT),
        }
        if self.config.frame_size:
            s = self.config.frame_size
            obs["frame"] = spaces.Box(0, 255, shape=(s, s, 3), dtype=np.uint8)
        return spaces.Dict(obs)

    # ------------------------------------------------------------ observation

    def _parts(self) -> tuple[np.ndarray, object]:
        """(top-value probability of each of :data:`PART_NAMES`, the per-part distributions),
        cached per (row, candidates): parsing labels is the costly part of a step."""
        key = (self._i, tuple(self._cands))
        if key not in self._parts_cache:
            from asktoact.grounding.parts import parts_from_labels

            parts = parts_from_labels(self._cands, self._probs[: len(self._cands)])
            top = np.array([parts.best(p)[1] for p in PART_NAMES], dtype=np.float32)
            self._parts_cache[key] = (np.clip(top, 0.0, 1.0), parts)
        return self._parts_cache[key]

    def _obs(self, parts) -> dict:
        k = self.config.top_k
        probs = np.zeros(k, dtype=np.float32)
        probs[: len(self._cands)] = self._probs[: len(self._cands)]
        margin = float(probs[0] - probs[1])
        labels = tuple(fit_text(c, MAX_LABEL) for c in self._cands) + ("",) * (k - len(self._cands))
        obs = {
            "command": fit_text(self.table.commands[self._i], MAX_TEXT),
            "labels": labels,
            "probs": probs,
            "margin": np.array([min(max(margin, 0.0), 1.0)], dtype=np.float32),
            "parts": parts[0].copy(),
            "questions": len(self._asked),
            "answer": fit_text(self._answer, MAX_TEXT),
        }
        if self.config.frame_size:
            obs["frame"] = self.table.frame(self._i).copy()  # never shared between calls
        return obs

    def _info(self, parts) -> dict:
        row = self.table.rows[self._i]
        return {
            "row": row["id"],
            "gold_label": row["label"],
            "candidates": list(self._cands),
            "parts": parts[1].to_dict(),
            "questions": list(self._asked),
            "action_mask": self.action_mask(),
            **({"outcomes": self._outcomes_info()} if self.config.outcomes else {}),
        }

    def _outcomes_info(self) -> dict:
        o = self.outcomes()
        return {"labels": list(o.labels), "group": list(o.group), "gold_group": o.gold_group}

    def outcomes(self):
        """The current candidates' :class:`~asktoact.policy.ask.Outcomes` from the episode's
        command-time pose (equal ids: one place; ``gold_group``: the gold label's, -1 none)."""
        from asktoact.policy.ask import Outcomes

        if self._probe is None:
            from asktoact.grounding.targets import read_label
            from asktoact.sim.outcomes import OutcomeProbe

            self._probe = OutcomeProbe(read_label)
        pose, world = self.table.pose(self._i)
        gold = self.table.rows[self._i]["label"]
        ids = self._probe.groups(world, pose, [*self._cands, gold])
        return Outcomes(tuple(self._cands), ids[:-1], ids[-1] if ids[-1] in ids[:-1] else -1)

    @property
    def candidates(self) -> list[str]:
        """The current candidate labels, most probable first (pruned by the answers so far)."""
        return list(self._cands)

    def action_mask(self) -> np.ndarray:
        """1 for actions that do what they say now: real candidates; asks while allowed."""
        k = self.config.top_k
        mask = np.zeros(self.action_space.n, dtype=np.int8)
        mask[: len(self._cands)] = 1
        if len(self._asked) < self.config.max_questions and len(self._cands) > 1:
            mask[k:] = 1
        return mask

    # ------------------------------------------------------------ episode

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """A row drawn by the seeded generator, or ``options["row"]`` (an index or a row id)."""
        super().reset(seed=seed)
        options = dict(options or {})
        n = len(self.table.rows)
        if "row" in options:
            row = options["row"]
            ids = [r["id"] for r in self.table.rows]
            self._i = ids.index(row) if isinstance(row, str) else int(row) % n
        else:
            self._i = int(self.np_random.integers(n))
        self._cands = list(self.table.labels[self._i])
        self._probs = np.array(self.table.probs[self._i], dtype=np.float64)
        self._asked, self._answer = [], ""
        parts = self._parts()
        return self._obs(parts), self._info(parts)

    def step(self, action):
        """Act on a candidate (ends the episode) or ask a question type (module docstring)."""
        a = int(action)
        k = self.config.top_k
        if not 0 <= a < self.action_space.n:
            raise ValueError(f"action {a} is outside Discrete({self.action_space.n})")
        forced = a >= k and len(self._asked) >= self.config.max_questions
        if a >= k and not forced and len(self._cands) > 1:
            return self._ask(self.qtypes[a - k])
        choice = 0 if (forced or a >= k or a >= len(self._cands)) else a
        return self._act(choice, forced=forced)

    def _act(self, choice: int, forced: bool):
        label = self._cands[choice]
        success, reason = self.table.strict_success(self._i, label, self.exec_config)
        parts = self._parts()
        info = self._info(parts)
        info.update(
            label=label,
            success=success,
            strict_reason=reason,
            forced_act=forced,
            label_correct=label == self.table.rows[self._i]["label"],
        )
        return self._obs(parts), float(success), True, False, info

    def _ask(self, qtype: str):
        from asktoact.policy.pruning import compatible
        from asktoact.policy.questions import build_question

        key = (qtype, self._cands[0], self._cands[1])
        if key not in self._questions:  # wording a question parses labels: once per pair
            self._questions[key] = build_question(qtype, *key[1:], self.config.protocol)
        question = self._questions[key]
        akey = (self._i, key, len(self._asked))
        if akey not in self._answers:  # every answer source is deterministic for its key
            self._answers[akey] = self._answer_to(question)
        value, source = self._answers[akey]
        self._answer = "" if value is None else str(value)
        if value is not None:
            keep = [
                i
                for i, c in enumerate(self._cands)
                if compatible(c, question.slot, value, question.proposed, question.options)
            ]
            if keep:
                probs = self._probs[keep]
                self._cands = [self._cands[i] for i in keep]
                self._probs = probs / probs.sum() if probs.sum() > 0 else probs
        self._asked.append(
            {"type": qtype, "text": question.text, "answer": value, "source": source}
        )
        parts = self._parts()
        info = self._info(parts)
        info.update(question=question.to_dict(), answer=value, answer_source=source)
        return self._obs(parts), -float(self.config.ask_cost), False, False, info

    def _answer_to(self, question) -> tuple[str | None, str]:
        from asktoact.policy.oracle import oracle_answer

        row = self.table.rows[self._i]
        if self.config.answers == "noisy":
            key = f"{row['id']}:{len(self._asked)}"
            return self.noisy.answer(question, row["label"], key), "noisy oracle"
        if self.config.answers == "real":
            from asktoact.evaluation.scout_answers import real_answer

            # read as a reply to our question (the env's question, not the wizard's words)
            return real_answer(question, row["commander_answer"]).value, "commander's reply"
        return oracle_answer(question, row["label"]), "oracle"

    def render(self):
        """The command-time frame (``render_mode="rgb_array"``), else None."""
        if self.render_mode != "rgb_array":
            return None
        if self.config.frame_size:
            return self.table.frame(self._i)
        return np.zeros((64, 64, 3), dtype=np.uint8)

    def close(self):
        """Free the simulators."""
        self.table.close()
        if self._probe is not None:
            self._probe.close()
