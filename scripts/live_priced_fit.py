"""The execution-priced policy fitted live on the demo model's embedded validation rows, with
and without their command-time poses (docs/policies.md, "In the loop"):

    MUJOCO_GL=egl python scripts/live_priced_fit.py

Prints the time each validation build took, how many rows have two or more candidates that end
in one place, and the fitted threshold and loss at alpha 0.1 and 0.05.
"""

from __future__ import annotations

import time

from asktoact.episodes.demo import demo_model
from asktoact.episodes.live_policy import live_validation
from asktoact.policy.priced import ExecutionPricedPolicy


def main() -> None:
    model = demo_model(log=lambda *a: None)
    t0 = time.time()
    labels = live_validation(model, "embedded")
    t1 = time.time()
    poses = live_validation(model, "embedded", poses="reenact")
    t2 = time.time()
    print(
        f"label-level validation {t1 - t0:.1f} s, with poses {t2 - t1:.1f} s, {len(poses.golds)} rows"
    )
    merged = sum(len(set(o.group)) < len(o.labels) for o in poses.outcomes)
    print(f"rows with merged candidates {merged}/{len(poses.golds)}")
    for alpha in (0.1, 0.05):
        for name, validation in (("label-level", labels), ("poses", poses)):
            policy = ExecutionPricedPolicy(alpha=alpha).fit(validation)
            print(alpha, name, round(policy.threshold, 4), policy.fitted)


if __name__ == "__main__":
    main()
