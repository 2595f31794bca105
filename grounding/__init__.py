"""grounding: command text (and command-time frame) -> distribution over action labels."""
