"""The default blueprint of a recording (it travels with the file).

Left: the 3D world (house, robot, camera frustums) over the dialogue and the episode index.
Right: the two camera frames, the labelled top-k candidates (with the speech tabs of a spoken
demo behind them), and two plots: the ask signals
(margin against tau, ``asked`` as markers) and the running accuracy and ask rate.
"""

from __future__ import annotations

from collections.abc import Sequence

import rerun.blueprint as rrb

from asktoact.recording import paths as P
from asktoact.recording.scene import house_eye

DIALOGUE_LEVELS = ("INFO", "WARN", "ERROR")
"""Dialogue lines shown; DEBUG lines (the grounding model, resets, the chase camera) stay in
the file and show when the view's level filter lets them."""
INDEX_ARCHETYPE = "EpisodeIndex"  # the recorder logs the index under this archetype name
EPISODE_COLUMNS = ("1 id", "2 command", "3 question", "4 answer", "5 robot said", "6 final",
                   "7 status", "8 gold", "9 correct")  # fmt: skip
"""Columns of the episode index (an empty question: it acted without asking). Rerun orders a
dataframe's component columns by name, so the names carry their place."""


def _eye(focus: Sequence[float] | None) -> rrb.EyeControls3D | None:
    """With a point (x, y): nearly straight down on it (walls are taller than a hallway is
    wide); with bounds (x0, y0, x1, y1): the whole box from the south; None: rerun's own."""
    if focus is None:
        return None
    vals = [float(v) for v in focus]
    if len(vals) == 4:
        position, target = house_eye(tuple(vals))
    elif len(vals) == 2:
        x, y = vals
        position, target = (x, y - 3.5, 16.0), (x, y, 0.0)
    else:
        raise ValueError(f"focus is (x, y) or (x0, y0, x1, y1), got {focus!r}")
    return rrb.EyeControls3D(position=position, look_target=target, eye_up=(0, 0, 1))


def _episode_index() -> rrb.DataframeView:
    return rrb.DataframeView(
        origin=P.EPISODES,
        name="Episode index (all columns)",
        query=rrb.archetypes.DataframeQuery(
            timeline=P.TIMELINE_EPISODE,
            select=[
                P.TIMELINE_EPISODE,
                *(
                    rrb.components.ComponentColumnSelector(
                        entity_path=f"/{P.EPISODES}", component=f"{INDEX_ARCHETYPE}:{c}"
                    )
                    for c in EPISODE_COLUMNS
                ),
            ],
        ),
    )


def _episode_table() -> rrb.Tabs:
    """The Episodes table (markdown, columns as wide as their words) before the dataframe of
    every index column (narrow columns, but sortable and complete)."""
    table = rrb.TextDocumentView(origin=P.EPISODES_TABLE, name="Episodes")
    return rrb.Tabs(table, _episode_index(), active_tab=0)


def _plots() -> rrb.Horizontal:
    signals = rrb.TimeSeriesView(
        origin=P.SIGNALS,
        contents=["$origin/**", f"- /{P.SIGNAL_ENTROPY}"],  # entropy stays in the file
        name="Ask signals: margin vs tau, asked",
        axis_y=rrb.archetypes.ScalarAxis(range=(-0.05, 1.8)),  # room above 1 for the legend
        plot_legend=rrb.PlotLegend(corner="LeftTop"),
    )
    progress = rrb.TimeSeriesView(
        origin=P.PROGRESS,
        name="Running accuracy and ask rate",
        axis_y=rrb.archetypes.ScalarAxis(range=(-0.05, 1.6)),
        plot_legend=rrb.PlotLegend(corner="LeftTop"),
    )
    return rrb.Horizontal(signals, progress)


def _speech_tabs() -> list:
    """What was heard and said (text, confidence), the waveform and the audio to play."""
    tabs = [
        rrb.TextLogView(origin=P.SPEECH_HEARD, name="Speech: heard and said"),
        rrb.Spatial2DView(origin=P.SPEECH_WAVEFORM, name="Speech waveform (x: seconds)"),
        rrb.TimeSeriesView(origin=P.SPEECH_CONFIDENCE, name="Recogniser confidence"),
    ]
    audio = getattr(rrb, "AudioView", None)  # rerun-sdk builds without audio views lack it
    return tabs + ([audio(origin=P.SPEECH_AUDIO, name="Speech audio")] if audio else [])


def blueprint(focus: Sequence[float] | None = None) -> rrb.Blueprint:
    """The default layout; ``focus`` frames the 3D view (see :func:`_eye`)."""
    cameras = rrb.Horizontal(
        rrb.Spatial2DView(origin=P.CAMERA_COMMAND, name="Camera at command"),
        rrb.Spatial2DView(origin=P.CAMERA_AFTER, name="Camera after action"),
    )
    candidates = rrb.Tabs(
        rrb.TextDocumentView(origin=P.CANDIDATES_TABLE, name="Top-k candidates"),
        rrb.BarChartView(origin=P.CANDIDATES_PROBS, name="Top-k probabilities (x: rank)"),
        # a parts model's per-part distributions (empty for other models)
        rrb.TextDocumentView(origin=P.CANDIDATES_PARTS_TABLE, name="Parts"),
        *_speech_tabs(),  # demo --audio / --speak: empty tabs otherwise, behind the first
    )
    dialogue = rrb.TextLogView(
        origin=P.DIALOGUE,
        name="Dialogue",
        columns=rrb.archetypes.TextLogColumns(
            timeline_columns=[rrb.encodings.TimelineColumn(P.TIMELINE_SIM, visible=False)],
            text_log_columns=[rrb.encodings.TextLogColumn("Body")],
        ),  # the entity, level and time columns say nothing here; the words need the width
        rows=rrb.archetypes.TextLogRows(filter_by_log_level=list(DIALOGUE_LEVELS)),
    )
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Horizontal(
                rrb.Spatial3DView(origin=P.WORLD, name="World", eye_controls=_eye(focus)),
                rrb.Vertical(cameras, candidates, _plots(), row_shares=[5, 4, 4]),
                column_shares=[3, 2],
            ),
            # the full width below: a sentence fits the Dialogue, a cell the Episodes table
            rrb.Horizontal(dialogue, _episode_table(), column_shares=[1, 1]),
            row_shares=[3, 2],
        ),
        rrb.TimePanel(timeline=P.TIMELINE_SIM, state="collapsed"),
        collapse_panels=True,
    )
