"""Every entity path and timeline name of a recording, in one place.

:mod:`asktoact.recording.recorder` writes them, :mod:`~asktoact.recording.layout` lays them out,
:mod:`~asktoact.recording.readback` and ``ask-to-act view`` read them back; no other module
names an entity path.
"""

from __future__ import annotations

APPLICATION_ID = "ask-to-act"

# ---------------------------------------------------------------- timelines
TIMELINE_EPISODE = "episode"  # sequence: the episode index
TIMELINE_SIM = "sim_time"  # duration: simulated seconds, cumulative over the run

# ---------------------------------------------------------------- the 3D world
WORLD = "world"
WORLD_PARTS = {"wall": "world/walls", "doorway": "world/doorways", "object": "world/objects",
               "floor": "world/floors"}  # fmt: skip
"""Box kind (sim's ``world.boxes()``) -> entity."""
ROOM_LABELS = "world/rooms"  # room names on the floors
ROBOT = "world/robot"  # the robot's pose (Transform3D) over sim time
ROBOT_BOXES = "world/robot/parts/boxes"  # chassis, plates, bumpers, camera mount (MJCF geoms)
ROBOT_WHEELS = "world/robot/parts/wheels"  # the four wheels (MJCF cylinders)
ROBOT_MARKER = "world/robot/marker"  # a bright heading arrow and a labelled beacon over it
TRAJECTORY = "world/trajectory"  # the current episode's path
TRAIL = "world/trail"  # every path of the run so far, faint (where the robot has been)
OBJECT_LABELS = "world/labels"  # names of the objects in the robot's current room
CAMERA_COMMAND_MOUNT = "world/cameras/command"  # Transform3D: where the command frame was taken
CAMERA_AFTER_MOUNT = "world/cameras/after"  # Transform3D: where the after-action frame was taken
CAMERA_COMMAND = "world/cameras/command/image"  # Pinhole + the command-time frame
CAMERA_AFTER = "world/cameras/after/image"  # Pinhole + the after-action frame

# ---------------------------------------------------------------- text and plots
DIALOGUE = "dialogue"  # one entity, so lines at the same time keep the order they were said
CANDIDATES = "candidates"
CANDIDATES_PROBS = "candidates/probs"  # bar chart (x = rank 1..k)
CANDIDATES_TABLE = "candidates/table"  # markdown: rank, probability, a bar, the label
CANDIDATES_PARTS = "candidates/parts"  # a parts model's per-part distributions (below)
CANDIDATES_PARTS_TABLE = "candidates/parts/all"  # markdown: every part's top values, per clause


def part_entity(part: str) -> str:
    """The entity of one part's top values (markdown: clause, value, probability, a bar):
    ``candidates/parts/kind`` ... ``candidates/parts/clauses`` (grounding/parts_view.py)."""
    return f"{CANDIDATES_PARTS}/{part}"


SIGNALS = "signals"
SIGNAL_MARGIN = "signals/margin"
SIGNAL_ENTROPY = "signals/entropy"
SIGNAL_TAU = "signals/tau"
SIGNAL_ASKED = "signals/asked"  # markers: 1 asked, 0 acted
PROGRESS = "progress"
PROGRESS_ACCURACY = "progress/accuracy"  # running accuracy of the final label (gold known)
PROGRESS_ASK_RATE = "progress/ask_rate"  # running share of episodes that asked
EPISODES = "episodes"  # the episode index: one row per episode (a dataframe, for tools)
EPISODES_TABLE = "episodes/table"  # markdown: the last episodes' rows, sized to their words
EPISODE_RECORD = "episode/record"  # the whole episode record as named values, for tools

# ---------------------------------------------------------------- speech (demo --audio, --speak)
SPEECH = "speech"
SPEECH_HEARD = "speech/heard"  # TextLog: what the recogniser heard, with its confidence
SPEECH_CONFIDENCE = "speech/confidence"  # Scalars: the recogniser's confidence per utterance
SPEECH_WAVEFORM = "speech/waveform"  # LineStrips2D: the utterance's envelope over seconds
SPEECH_AUDIO = "speech/audio"  # AssetAudio (where rerun-sdk has it): the utterance as WAV
