"""Ask-to-Act: decide, for each spoken robot command, whether to act now or ask one question.

The installed namespace maps the repository's top-level folders:
``asktoact.grounding`` (grounding/), ``asktoact.policy`` (policy/), ``asktoact.sim`` (sim/),
``asktoact.scenes`` (scenes/). This package itself holds the only code where the layers meet:
the command-line interface, the episode runner and the Rerun recording module.
"""

__version__ = "0.1.0"
