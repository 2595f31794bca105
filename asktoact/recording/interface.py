"""The recorder interface: what a run logs one episode through, whoever writes the file.

:class:`EpisodeRecorder` is the one shape of a recorder. The runner, the session and the
commands call only these methods, so a recorder that logs on a worker thread of this process
(:class:`~asktoact.recording.recorder.Recorder`) and one that logs from the logging process
(:class:`~asktoact.recording.process.ProcessRecorder`) are interchangeable; the registry of
recorders is :data:`asktoact.recording.process.RECORDERS`. This module imports no Rerun, so
code that only speaks of recorders stays light.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class EpisodeRecorder(Protocol):
    """The calls of one run's recording, in the order an episode makes them."""

    spans: list[tuple[float, float]]  # (start, end) of each episode on the sim-time timeline

    @property
    def urls(self) -> dict[str, str]:
        """The live stream's URLs (``viewer``, ``grpc``); empty for a file-only recording."""
        ...

    def log_env(self, env: Any) -> None:
        """The static scene of an environment (house, robot), once per run."""
        ...

    def begin_episode(
        self,
        index: int,
        command: str,
        frame: np.ndarray | None,
        pose=None,
        episode_id: str | None = None,
        state=None,
    ) -> None:
        """Start episode ``index``: the command and its command-time frame."""
        ...

    def log_candidates(
        self,
        labels: Sequence[str],
        probs: Sequence[float],
        margin: float,
        entropy: float,
        tau: float,
    ) -> None:
        """The top-k candidates and the ask signals."""
        ...

    def log_parts(self, parts: dict) -> None:
        """A parts model's per-part distributions of the command (the episode record's
        ``parts``, grounding/parts_view.py): one table per part beside the candidates."""
        ...

    def log_decision(
        self, asked: bool, question: str | None = None, slot: str | None = None
    ) -> None:
        """The ask decision, and the question when one was asked."""
        ...

    def log_answer(self, text: str | None, value: str | None, cancel: bool = False) -> None:
        """The answer as given and what was read from it (a slot value, a call-off)."""
        ...

    def log_speech(
        self,
        who: str,
        text: str,
        confidence: float | None = None,
        samples=None,
        rate: int = 16000,
        role: str = "",
    ) -> None:
        """One utterance heard (``who="person"``, with the recogniser's confidence) or spoken
        (``"robot"``), with its samples (int16 at ``rate`` Hz) when there are any."""
        ...

    def log_action(self, label: str, said: Sequence[str] = ()) -> None:
        """What the robot says before it acts, then the final label the controller executes."""
        ...

    def log_execution(
        self,
        result: dict,
        frame: np.ndarray | None = None,
        render: Callable | None = None,
        state=None,
    ) -> float:
        """The executed motion and its status; returns the episode's sim seconds."""
        ...

    def end_episode(self, record: dict, duration: float) -> None:
        """The verdict and the whole record; the clock advances by ``duration``."""
        ...

    def close(self) -> None:
        """Finish the file (and the stream); errors of the logging are raised here."""
        ...


RECORDER_METHODS = (
    "log_env",
    "begin_episode",
    "log_candidates",
    "log_parts",
    "log_decision",
    "log_answer",
    "log_speech",
    "log_action",
    "log_execution",
    "end_episode",
    "close",
)
"""The methods of :class:`EpisodeRecorder` (a test checks every registered recorder has them
with the same parameters)."""
