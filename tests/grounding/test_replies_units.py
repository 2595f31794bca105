"""A number's unit decides its slot: a length is never an angle and degrees are never a length."""

import pytest

from asktoact.grounding.replies import read_reply


@pytest.mark.parametrize(
    "text, asked, slots",
    [
        ("two meters", "angle", {"distance": "2 meters"}),
        ("20 cm", "angle", {"distance": "0.2 meters"}),
        ("scoot ahead 20 cm", "angle", {"direction": "forward", "distance": "0.2 meters"}),
        ("90 degrees", "distance", {"angle": "90 degrees"}),
        ("45", "angle", {"angle": "45 degrees"}),
        ("90", "distance", {"distance": "90 feet"}),
    ],
)
def test_unit_decides_the_slot(text, asked, slots):
    assert read_reply(text, asked, []).slots == slots
