"""Where grounding meets the world: the place source of the goto-target ranker.

``asktoact.grounding.referring`` ranks goto targets by their geometry from the robot's pose but
imports nothing of the simulator (the layers import downwards only); :func:`install` hands it
:func:`asktoact.sim.referents.place_features`. The command line installs it before every
command, and so do each spawned worker and Ray task (:mod:`asktoact.parallel`) and the
grounding benchmark's fresh process; a library caller that loads a parts model calls it once.
"""

from __future__ import annotations


def install() -> None:
    """Give the referring ranker the simulator's places (idempotent)."""
    from asktoact.grounding import referring
    from asktoact.sim import referents

    referring.set_place_source(referents.place_features)
