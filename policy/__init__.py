"""policy: a distribution over action labels -> act now, or ask one question and then act."""
