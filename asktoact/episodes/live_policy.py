"""``--policy NAME`` in the live loop (``demo``, ``run``): a registry policy fitted at start.

``--policy`` names either a ``policy.json`` (or the folder of one) that ``ask-to-act eval``
wrote, or a name of the ask-policy registry. A name is fitted now, on the validation split of
the data the model was trained on (its ``metrics.json``; the embedded data for the demo
model), with the exact oracle's one-question outcomes (pruning the top-k) as the counterfactual;
the fitted policy is what ``eval --policy NAME`` would have saved.

In the loop the execution-priced policy groups the top candidates by where the simulator says
they leave the robot from its current pose (the runner's probe). Its fit needs the same for the
validation rows: with ``--policy-poses`` (a frames folder of ``ask-to-act data frames``, or
``reenact``: replay the data's trials from the world's start, as ``Dialogue-v0`` does for the
embedded data) every validation row's top-k and gold label are executed from its command-time
pose (about a second per row), so the risk-control fit is the offline one. Without it the
policy is fitted with every candidate its own outcome (label-level loss, which is never below
the execution-level loss on the same rows: more questions, the same guarantee direction).
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np

from asktoact.errors import AskToActError
from asktoact.grounding.schema import DEFAULT_SEED
from asktoact.policy.registry import ASK_POLICIES, NEEDS_OUTCOMES, make_policy


def is_policy_name(policy: str | None) -> bool:
    """Whether ``--policy`` names a registry entry (not a policy.json path)."""
    return policy is not None and policy in ASK_POLICIES and not Path(policy).exists()


def model_data(model_dir: str | None) -> str:
    """The data folder a model was trained on (its metrics.json), else the embedded data."""
    if model_dir is None:
        return "embedded"
    try:
        metrics = json.loads((Path(model_dir) / "metrics.json").read_text(encoding="utf-8"))
        return str(metrics.get("settings", {}).get("data") or "embedded")
    except (OSError, ValueError, AttributeError):
        return "embedded"


POSE_SOURCES = ("reenact",)
"""``--policy-poses`` besides a frames folder."""


def live_validation(
    model,
    data: str,
    *,
    seed: int = DEFAULT_SEED,
    k: int = 5,
    protocol=None,
    poses: str | None = None,
    limit: int | None = None,
):
    """The :class:`~asktoact.policy.ask.Validation` of ``data``'s validation split for ``model``:
    raw probabilities, the top-1's correctness and the typed question's pruned outcome; with
    ``poses`` (a frames folder or ``reenact``) each row's candidates grouped by where they leave
    the robot from its command-time pose (:func:`pose_outcomes`). ``limit``: the first rows."""
    from asktoact.grounding.data import load_splits
    from asktoact.policy import AskToAct, QuestionTyper, ThresholdPolicy, oracle_answer
    from asktoact.policy.ask import Outcomes, Validation
    from asktoact.policy.questions import PAPER
    from asktoact.policy.signals import top_k

    splits = load_splits(data, seed=seed)
    rows = splits["validation"][:limit] if limit else splits["validation"]
    classes = tuple(str(c) for c in model.classes_)
    probs = np.asarray(model.predict_proba([r["instruction"] for r in rows]), dtype=np.float64)
    typer = QuestionTyper(protocol=protocol or PAPER)
    probe = AskToAct(policy=ThresholdPolicy(tau=0.0), typer=typer, mechanism="prune", k=k)
    now, asked, outcomes = [], [], []
    for p, row in zip(probs, rows, strict=True):
        d = probe.decide(p, classes, row["instruction"], force_ask=True)
        final = probe.resolve(d, oracle_answer(d.question, row["label"])).final
        now.append(d.top_labels[0] == row["label"])
        asked.append(final == row["label"])
        labels = tuple(classes[i] for i in top_k(p, k))
        gold = labels.index(row["label"]) if row["label"] in labels else -1
        outcomes.append(Outcomes(labels, tuple(range(len(labels))), gold))
    if poses:
        outcomes = pose_outcomes(model, rows, splits, poses, k=k, seed=seed)
    counts = Counter(r["label"] for r in splits["train"])
    return Validation(
        probs,
        classes,
        [r["label"] for r in rows],
        [r["instruction"] for r in rows],
        now,
        asked,
        train_counts=np.array([counts.get(c, 0) for c in classes]),
        groups=[str(r.get("file_name") or r["id"]) for r in rows],
        outcomes=outcomes,
        seed=seed,
        protocol=typer.protocol,
    )


def check_poses(poses: str | None) -> None:
    """A clear error for a ``--policy-poses`` that is neither a folder nor 'reenact'."""
    if poses and poses not in POSE_SOURCES and not Path(poses).is_dir():
        raise AskToActError(f"--policy-poses: {poses!r} is neither a frames folder nor 'reenact'")


def pose_outcomes(model, rows, splits, poses: str, *, k: int = 5, seed: int = DEFAULT_SEED):
    """Per row, the top-k candidates (and the gold label) executed from the row's command-time
    pose and grouped into outcomes (:class:`~asktoact.sim.outcomes.OutcomeProbe`, the runner's
    tolerances); poses from a frames folder, or ``reenact`` (replay each trial from the world's
    start: :class:`~asktoact.envs.episodes.RowTable`)."""
    from asktoact.envs.episodes import RowTable
    from asktoact.grounding.targets import read_label
    from asktoact.policy.ask import Outcomes
    from asktoact.sim.outcomes import OutcomeProbe

    check_poses(poses)
    every = [r for split in splits.values() for r in split]
    table = RowTable(
        list(rows),
        model,
        k,
        commands=[r["instruction"] for r in rows],
        all_rows=every,
        frames_dir=None if poses in POSE_SOURCES else poses,
        seed=seed,
    )
    probe, out = OutcomeProbe(read_label), []
    try:
        for i, row in enumerate(rows):
            labels = tuple(table.labels[i])
            pose, world = table.pose(i)
            ids = probe.groups(world, pose, [*labels, row["label"]])
            out.append(Outcomes(labels, ids[:-1], ids[-1] if ids[-1] in ids[:-1] else -1))
    finally:
        probe.close()
        table.close()
    return out


def fit_live_policy(
    name: str,
    model,
    model_dir: str | None,
    log=print,
    seed: int = DEFAULT_SEED,
    poses: str | None = None,
):
    """The registry policy ``name`` fitted on the model's validation rows (module doc);
    ``poses``: where the validation rows' command-time poses come from (outcome policies)."""
    data = model_data(model_dir)
    log(f"fitting the {name} ask policy on the validation split of {data}")
    poses = poses if name in NEEDS_OUTCOMES else None
    check_poses(poses)
    if poses:
        log(f"executing each validation row's candidates from its command-time pose ({poses})")
    try:
        validation = live_validation(model, data, seed=seed, poses=poses)
        policy = make_policy(name).fit(validation)
    except ValueError as exc:
        raise AskToActError(f"cannot fit the {name} policy on {data}: {exc}") from None
    if name in NEEDS_OUTCOMES and not poses:
        log(
            f"note: {name} was fitted on label-level outcomes (no poses for {data}'s validation "
            "rows; --policy-poses gives them); in the loop it groups candidates by what the "
            "simulator says they do from the robot's pose"
        )
    return policy
