"""What one episode shows as rows and text: world boxes, labelled candidate bars, the episode
index row, the dialogue's verdict lines, and small pose helpers. Pure functions of the data,
used by :class:`~asktoact.recording.recorder.Recorder`."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import rerun as rr

from asktoact.recording.layout import EPISODE_COLUMNS

JUMP_M, JUMP_DEG = 0.02, 1.0  # a start pose this far from the last end pose was a reset
KIND_COLOR = {"wall": (170, 170, 180, 255), "doorway": (90, 200, 120, 120),
              "object": (220, 140, 60, 255), "floor": (235, 230, 215, 60)}  # fmt: skip
"""Fallback colours when a box carries none."""


def world_boxes(kind: str, items: list[dict]) -> rr.Boxes3D:
    """One kind of world box; objects carry their names (shown on hover: the names of the
    robot's current room are drawn by :data:`~asktoact.recording.paths.OBJECT_LABELS`, so 37
    labels never pile up) and are turned by their yaw."""
    colors = [rgba255(b.get("rgba"), KIND_COLOR.get(kind, (200, 200, 200, 255))) for b in items]
    labelled = kind == "object"
    return rr.Boxes3D(
        centers=[tuple(b["center"]) for b in items],
        half_sizes=[tuple(b["half_size"]) for b in items],
        rotation_axis_angles=[
            rr.RotationAxisAngle(axis=(0, 0, 1), degrees=float(b.get("yaw_deg", 0.0)))
            for b in items
        ],
        colors=colors,
        labels=[str(b.get("name", "")) for b in items] if labelled else None,
        show_labels=False if labelled else None,
        fill_mode="solid" if kind != "doorway" else "majorwireframe",
    )


def index_row(rec: dict) -> dict[str, str]:
    """The episode's row of the index: id, command, the question (empty: it acted at once),
    the answer and what was read from it, what the robot said (the record's ``said``, the
    Dialogue's words), final, status, gold and correct (✓ / ✗ / – without a gold label), all as
    display strings."""
    asked = bool(rec.get("asked"))
    question = (rec.get("question") or {}).get("text") if asked else None
    answer = ""
    if asked:
        cancel = rec.get("status") == "cancelled"
        answer = answer_line(rec.get("answer_text"), rec.get("answer_value"), cancel)
        answer = answer.removeprefix("answer: ")
    correct = rec.get("correct")
    values = (
        str(rec.get("id") if rec.get("id") not in (None, "") else rec.get("index")),
        str(rec.get("instruction") or ""),
        str(question or ""),
        answer,
        " ".join(str(w) for w in rec.get("said") or [] if w),
        str(rec.get("final_label") or ""),
        str(rec.get("status") or ""),
        str(rec.get("gold_label") or ""),
        "✓" if correct is True else "✗" if correct is False else "–",
    )
    # an empty cell is a dash: rerun may drop an empty string's column from a batched row
    return dict(zip(EPISODE_COLUMNS, (v if v else EMPTY_CELL for v in values), strict=True))


EMPTY_CELL = "-"
"""What the index shows where a field is empty (no question: it acted at once; no gold)."""
TABLE_EPISODES = 30
"""The Episodes table shows this many of the latest episodes (each episode logs the table)."""
TABLE_CELL = 48
"""A cell of the Episodes table longer than this is cut on a word, with an ellipsis."""


def index_markdown(index: Sequence[dict]) -> str:
    """The last :data:`TABLE_EPISODES` rows of the index as a markdown table, columns sized to
    their words: id, command, the question (none: it acted at once), status, correct and what
    the robot said (the Dialogue's words, cut on a word)."""
    from asktoact.grounding.phrases import quote

    def cell(text: str, limit: int = TABLE_CELL) -> str:
        return quote(text, limit)[1:-1].replace("|", "\\|") if text != EMPTY_CELL else text

    head = "| # | command | question | status | ok | robot said |\n|---|---|---|---|---|---|"
    lines = [head]
    for row in list(index)[-TABLE_EPISODES:]:
        v = list(row.values())  # EPISODE_COLUMNS order
        lines.append(
            f"| {cell(v[0], 16)} | {cell(v[1], 32)} | {cell(v[2], 52) or '-'} | "
            f"{v[6]} | {v[8]} | {cell(v[4], 90)} |"
        )
    return "\n".join(lines)


OWN_STATUS = ("cancelled", "rejected", "unanswered")  # the episode sets them, not the executor


DIALOGUE_WIDTH = 88
"""Characters of a Dialogue line: a longer sentence goes on on indented lines (rerun's text
log shows one line of each entry, cut at the view's edge)."""
CONTINUED = "    "
"""The start of a Dialogue line that goes on with the sentence above it."""


def wrapped(text: str, width: int = DIALOGUE_WIDTH) -> list[str]:
    """One Dialogue entry as lines of at most ``width`` characters: the first as it starts,
    the rest indented by :data:`CONTINUED` (cut between words)."""
    import textwrap

    return textwrap.wrap(
        text, width, subsequent_indent=CONTINUED, break_long_words=False, break_on_hyphens=False
    ) or [text]


def robot_lines(words: str, width: int = DIALOGUE_WIDTH) -> list[str]:
    """The Dialogue lines of one sentence the robot says: "robot says: ..." and, for a long one,
    indented lines that go on with it (:func:`said_in_dialogue` joins them back)."""
    return wrapped(f"robot says: {words}", width)


def said_in_dialogue(texts: Sequence[str]) -> list[str]:
    """The sentences the robot said in a run of Dialogue lines (:func:`robot_lines` undone)."""
    out: list[str] = []
    saying = False  # the last entry that began was a "robot says" one
    for text in texts:
        if text.startswith("robot says: "):
            out.append(text.removeprefix("robot says: "))
            saying = True
        elif text.startswith(CONTINUED) and saying:
            out[-1] += " " + text.strip()
        elif not text.startswith(CONTINUED):
            saying = False
    return out


def answer_line(text: str | None, value: str | None, cancel: bool = False) -> str:
    """The Dialogue's line of a reply: its words and what was read from them, never ``None``."""
    shown = text if text and str(text).strip() else "(no answer)"
    read = "call-off" if cancel else value if value else "nothing usable"
    return f"answer: {shown} -> {read}"


def verdict_lines(rec: dict, skip_said: int = 0) -> list[tuple[str, str]]:
    """Dialogue lines at the end of an episode: what the robot said (the record's ``said``,
    less the first ``skip_said`` lines, logged before the action), a status of the episode's
    own (cancelled, rejected), the grounding model and the image it read, then the gold label
    and the correctness when the gold is known."""
    i = rec.get("index")
    said = list(rec.get("said") or [])[skip_said:]
    lines = [(f"robot says: {words}", "INFO") for words in said if words]  # wrapped when logged
    if rec.get("status") in OWN_STATUS:
        lines.append((f"[{i}] status: {rec['status']}", "WARN"))
    if rec.get("grounding_model"):
        image = rec.get("grounding_image") or "none"
        lines.append((f"grounding: {rec['grounding_model']}; image: {image}", "DEBUG"))
    gold, correct = rec.get("gold_label"), rec.get("correct")
    if gold is not None and correct is not None:
        mark = "✓ correct" if correct else f"✗ wrong (final: {rec.get('final_label')})"
        lines.append((f"[{i}] gold: {gold}  {mark}", "INFO" if correct else "WARN"))
    return lines


def moved(last: dict | None, pose: dict) -> bool:
    if last is None:
        return False
    d = float(np.hypot(float(pose["x"]) - float(last["x"]), float(pose["y"]) - float(last["y"])))
    turn = abs((float(pose.get("yaw_deg", 0)) - float(last.get("yaw_deg", 0)) + 180) % 360 - 180)
    return d > JUMP_M or turn > JUMP_DEG


def where(pose: dict) -> str:
    return f"({float(pose['x']):.1f}, {float(pose['y']):.1f}) heading {float(pose.get('yaw_deg', 0)):.0f} deg"


def downsample(points: list, n: int) -> list:
    if len(points) <= n:
        return points
    idx = np.unique(np.linspace(0, len(points) - 1, n).round().astype(int))
    return [points[i] for i in idx]


def rgba255(rgba, fallback) -> tuple[int, int, int, int]:
    if rgba is None:
        return tuple(fallback)
    vals = [float(v) for v in rgba]
    if len(vals) == 3:
        vals.append(1.0)
    if max(vals) <= 1.0:
        vals = [v * 255.0 for v in vals]
    return tuple(int(round(min(max(v, 0.0), 255.0))) for v in vals[:4])


def candidates_markdown(labels: Sequence[str], probs: Sequence[float], width: int = 20) -> str:
    """The top-k as a markdown table that is also a bar chart: rank, probability, a bar of
    block characters (``width`` for p = 1) and the label, so each bar names its class."""
    rows = ["| # | p | | label |", "|---|---|---|---|"]
    for i, (label, p) in enumerate(zip(labels, probs, strict=True), 1):
        safe = str(label).replace("|", "\\|")
        bar = "█" * int(round(float(p) * width)) or "▏"
        rows.append(f"| {i} | {float(p):.3f} | `{bar}` | {safe} |")
    return "\n".join(rows)


def part_markdown(parts: dict, part: str, width: int = 20) -> str:
    """One part's top values (grounding/parts_view.py's record form) as a markdown table of
    labelled bars: where (clause 1, ..., or command), probability, a bar, the value."""
    from asktoact.grounding.parts_view import part_rows

    rows = [f"**{part}**", "", "| where | p | | value |", "|---|---|---|---|"]
    for where, value, p in part_rows(parts, part):
        bar = "█" * int(round(p * width)) or "▏"
        safe = str(value).replace("|", "\\|")
        rows.append(f"| {where} | {p:.3f} | `{bar}` | {safe} |")
    return "\n".join(rows)


def parts_markdown(parts: dict) -> str:
    """Every part's top values in one markdown table (one row per clause and part), then each
    part head's own top classes."""
    from asktoact.grounding.parts_view import PARTS_SHOWN, part_rows

    def cell(items) -> str:
        return ", ".join(f"{v} {p:.2f}" for v, p in items).replace("|", "\\|") or "—"

    title = f"per-part distributions ({parts.get('source', '?')})"
    rows = [title, "", "| part | where | top values (p) |", "|---|---|---|"]
    for part in PARTS_SHOWN:
        by_where: dict[str, list] = {}
        for where, value, p in part_rows(parts, part):
            by_where.setdefault(where, []).append((value, p))
        for where, items in by_where.items():
            rows.append(f"| {part} | {where} | {cell(items)} |")
    heads = parts.get("heads") or {}
    if heads:
        rows += ["", "| head | top classes (p) |", "|---|---|"]
        rows += [f"| {h} | {cell(d.items())} |" for h, d in heads.items()]
    return "\n".join(rows)
