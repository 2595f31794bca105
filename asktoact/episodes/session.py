"""A live session: the model, agent, world and recorder that ``demo`` and ``run`` put around one
:class:`~asktoact.episodes.runner.EpisodeRunner`, and the summary of the episodes it ran.

The commands only read options into a :class:`SessionConfig` and print; what is built, from
which defaults, and how a run's numbers are computed lives here.
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

from asktoact.episodes.record import EpisodeRecord
from asktoact.errors import AskToActError
from asktoact.grounding.schema import DEFAULT_SEED
from asktoact.sim.config import RESET_SEED


@dataclass
class SessionConfig:
    """What a live session is made of; every field is an option of ``demo`` and ``run``."""

    model: str | None = None  # model folder; None: the cached demo model (demo only)
    policy: str | None = field(  # a registry name or a policy.json of `eval`; None: a threshold
        default=None,
        metadata={
            "help": "an ask policy: a registry name ({names}), fitted now on the validation "
            "split of the model's data, or a policy.json of `ask-to-act eval`; none: a "
            "margin threshold"
        },
    )
    policy_poses: str | None = field(
        default=None,
        metadata={
            "help": "fitting execution-priced: the validation rows' command-time poses, a "
            "frames folder (ask-to-act data frames) or 'reenact' (replay the data's trials); "
            "every row's candidates are then executed (about 1 s a row); none: label-level"
        },
    )
    tau: float | None = field(
        default=None, metadata={"help": "ask threshold in [0, 1], overrides the policy's"}
    )
    mechanism: str | None = (
        None  # prune | rerun | fill | parts; None: parts for a person, else the policy's
    )
    world: str = field(
        default="main", metadata={"help": "registered world name or a spec .toml path"}
    )
    start: str | None = field(
        default=None, metadata={"help": "start place or room; none: the world's default start"}
    )
    seed: int = field(default=RESET_SEED, metadata={"help": "reset seed of every episode"})
    # the viewer's frames; the sim's default
    size: str = field(default="320x240", metadata={"help": "camera frame size WxH"})

    def frame_size(self) -> tuple[int, int]:
        """(width, height) of ``size``; a clear error when it is not WxH."""
        try:
            w, h = (int(v) for v in self.size.lower().split("x"))
        except ValueError:
            raise AskToActError(f"--size must look like 160x120, got {self.size!r}") from None
        if w < 1 or h < 1:
            raise AskToActError(f"--size needs a positive width and height, got {self.size!r}")
        return w, h


def open_session(
    cfg: SessionConfig, answers, recording=None, log: Callable = print, *, person: bool = False
):
    """(runner, start): model, agent, env (reset at the start) and recorder, wired together.

    ``recording`` is a :class:`~asktoact.recording.recorder.RecordingConfig` or None; its
    ``focus`` is the whole house (the world's bounds) when it has none."""
    from asktoact.acting import start_options
    from asktoact.episodes.dialogue import world_place_names
    from asktoact.episodes.live_policy import fit_live_policy, is_policy_name
    from asktoact.episodes.runner import EpisodeRunner, RunnerConfig
    from asktoact.sim import SimConfig, make_env

    model = load_or_demo_model(cfg.model, log=log)
    named = is_policy_name(cfg.policy)  # a registry name: fitted now (episodes/live_policy.py)
    try:
        agent = make_agent(
            None if named else cfg.policy, None if named else cfg.tau, cfg.mechanism, live=person
        )
        if named:
            agent = replace(
                agent,
                policy=_tuned(
                    fit_live_policy(cfg.policy, model, cfg.model, log=log, poses=cfg.policy_poses),
                    cfg.tau,
                ),
            )
        agent = replace(agent, choices=person)  # a person is asked to choose between outcomes
        w, h = cfg.frame_size()
        env = make_env(cfg.world, config=SimConfig(width=w, height=h))
    except ValueError as exc:
        raise AskToActError(str(exc)) from None
    start = cfg.start or env.world.default_start
    env.reset(seed=cfg.seed, options=start_options({"start": start}))
    recorder = None
    if recording is not None:
        from asktoact.recording.process import open_recorder

        if recording.focus is None:  # the 3D view opens framed on the whole house
            recording = replace(recording, focus=tuple(float(v) for v in env.world.bounds()))
        recorder = open_recorder(recording)
    # A person at the loop (the demo) gets the reject option and the unknown-place check.
    reject = live_reject(model, None if named else cfg.policy, cfg.model) if person else None
    if person:  # fill writes a place the command names (or nearly names) into the candidates
        agent = replace(agent, places=world_place_names(env))
        reject = reject.knowing(agent.places)  # the names of things in its world are known
    probe = None
    if getattr(agent.policy, "uses_outcomes", False):  # it asks only when outcomes differ
        from asktoact.grounding.targets import read_label
        from asktoact.sim.outcomes import OutcomeProbe

        probe = (OutcomeProbe(read_label), cfg.world)
    runner = EpisodeRunner(
        model,
        agent,
        env,
        answers,
        recorder,
        RunnerConfig(seed=cfg.seed),
        reject=reject,
        probe=probe,
    )
    return runner, start


# ---------------------------------------------------------------- the run factories


def load_or_demo_model(model_dir: str | None, log: Callable[[str], None] = print):
    """``--model DIR`` when given, else the cached demo model."""
    if model_dir is None:
        from asktoact.episodes.demo import demo_model

        return demo_model(log=log)
    from asktoact.grounding.models import load_model

    return load_model(model_dir)


LIVE_MECHANISM = "parts"
"""The live loop asks about the part of the command worth most and applies the answer to the
whole label space (policy/parts.py; it beats ``fill`` on the held-out wizard exchanges, 0.4586
against 0.4135, docs/policy.md); ``--mechanism fill`` writes the answer into the leading
candidates instead, and ``prune`` or ``rerun`` runs the paper's mechanisms."""


def make_agent(
    policy_path: str | None, tau: float | None, mechanism: str | None, *, live: bool = False
):
    """The AskToAct agent: from ``policy.json`` when given (``ask-to-act eval`` writes it),
    else a margin threshold; ``tau`` / ``mechanism`` override either. With a person at the loop
    (``live``) the mechanism is :data:`LIVE_MECHANISM` unless ``mechanism`` names another; a
    scripted run keeps the policy's (prune without a policy)."""
    from asktoact.policy import AskToAct, ThresholdPolicy, load_agent

    if policy_path is not None:
        agent = load_agent(policy_path)
    else:
        agent = AskToAct(policy=ThresholdPolicy())  # the defaults
    mechanism = mechanism or (LIVE_MECHANISM if live else None)
    # Overrides build new objects with dataclasses.replace, so their
    # __post_init__ validation runs again instead of being bypassed by attribute assignment.
    try:
        if tau is not None:
            if not isinstance(agent.policy, ThresholdPolicy):
                raise AskToActError("--tau applies to a threshold policy, not a learned one")
            agent = replace(agent, policy=replace(agent.policy, tau=float(tau)))
        if mechanism is not None:
            agent = replace(agent, mechanism=mechanism)
    except ValueError as exc:
        raise AskToActError(str(exc)) from None
    return agent


def live_reject(
    model, policy_path: str | None, model_dir: str | None = None, seed: int = DEFAULT_SEED
):
    """The reject option for the live loop: ``reject.json`` beside ``policy.json`` when there is
    one (``ask-to-act eval`` writes it), else fitted now on the validation split of the data the
    model was trained on (its ``metrics.json``; the embedded data for the demo model)."""
    from asktoact.grounding.data import load_splits
    from asktoact.policy.reject import REJECT_FILE, RejectOption

    if policy_path is not None:
        folder = Path(policy_path)
        folder = folder if folder.is_dir() else folder.parent
        if (folder / REJECT_FILE).is_file():
            return RejectOption.load(folder)
    data = "embedded"
    if model_dir is not None:
        try:
            metrics = json.loads((Path(model_dir) / "metrics.json").read_text(encoding="utf-8"))
            data = str(metrics.get("settings", {}).get("data") or "embedded")
        except (OSError, ValueError, AttributeError):
            data = "embedded"
    splits = load_splits(data, seed=seed)
    val = [r["instruction"] for r in splits["validation"]]
    probs = model.predict_proba(val)
    return RejectOption.fit((r["instruction"] for r in splits["train"]), val, probs)


def _tuned(policy, tau: float | None):
    """``--tau`` over a fitted policy that has one (a margin or learned threshold)."""
    if tau is None:
        return policy
    if not hasattr(policy, "tau"):
        raise AskToActError(f"--tau applies to a threshold policy, not to {policy.name}")
    return replace(policy, tau=float(tau))


OUTCOMES = ("acted at once", "asked then acted", "did nothing", "failed")
"""What an episode came to, in the order the summaries count them: it acted (without or after a
question, and the motion ended ok), it did nothing (a refused command, a called-off answer, a
place it does not know), or the motion failed (blocked, timeout, unsupported)."""
NOTHING_WHY = {"rejected": "not understood", "cancelled": "called off",
               "unanswered": "no usable answer", "unresolved": "unresolved"}  # fmt: skip


def outcome_of(rec: EpisodeRecord) -> str:
    """Which of :data:`OUTCOMES` an episode came to."""
    if rec.status in NOTHING_WHY or rec.status is None:
        return "did nothing"
    if rec.status != "ok":
        return "failed"
    return "asked then acted" if rec.asked else "acted at once"


def outcome_counts(records: Sequence[EpisodeRecord]) -> dict[str, int]:
    """How many episodes came to each of :data:`OUTCOMES` (every key, zeros included)."""
    counts = Counter(outcome_of(r) for r in records)
    return {k: counts.get(k, 0) for k in OUTCOMES}


def outcome_line(records: Sequence[EpisodeRecord], wall_seconds: float) -> str:
    """The demo's closing line: "11 episodes: 4 acted at once, 4 asked then acted, 3 did nothing
    (1 not understood, 1 called off, 1 unresolved), 0 failed; 8.6 s"."""
    counts = outcome_counts(records)
    why = Counter(
        NOTHING_WHY.get(r.status, "no status") for r in records if outcome_of(r) == "did nothing"
    )
    parts = [f"{n} {k}" for k, n in counts.items()]
    if why:
        parts[2] += " (" + ", ".join(f"{n} {w}" for w, n in why.items()) + ")"
    if counts["failed"]:
        failed = Counter(r.status for r in records if outcome_of(r) == "failed")
        parts[3] += " (" + ", ".join(f"{n} {s}" for s, n in failed.items()) + ")"
    n = len(records)
    return f"{n} episode{'s' if n != 1 else ''}: {', '.join(parts)}; {wall_seconds:.1f} s"


def run_summary(records: Sequence[EpisodeRecord], wall_seconds: float) -> dict:
    """Accuracy (over records with a gold label), ask rate, execution statuses and wall time."""
    n = len(records)
    if n == 0:
        raise AskToActError("no episodes ran")
    scored = [r for r in records if r.correct is not None]
    accuracy = sum(r.correct for r in scored) / len(scored) if scored else None
    return {
        "episodes": n,
        "accuracy": None if accuracy is None else round(accuracy, 4),
        "scored_episodes": len(scored),
        "ask_rate": round(sum(r.asked for r in records) / n, 4),
        "status": dict(Counter(r.status for r in records)),
        "outcomes": outcome_counts(records),
        "wall_seconds": round(wall_seconds, 2),
        "seconds_per_episode": round(wall_seconds / n, 4),
    }


def session_settings(cfg: SessionConfig, **more) -> dict:
    """The settings that made a run, for its output's metadata (the seed among them)."""
    return {**asdict(cfg), **more}
