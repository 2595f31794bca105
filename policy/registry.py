"""The registry of ask policies, and their entry of ``policy.json``.

One explicit dict, name -> class; every class has the :class:`~asktoact.policy.ask.AskPolicy`
interface (``fit(validation)``, ``decide(prediction)``, ``to_dict`` / ``from_dict``). The
commands read their ``--policy`` choices and help from here (:func:`policy_help`).

=========================  ==============================================================  ============
name                       asks when                                                       module
=========================  ==============================================================  ============
``threshold``              the raw-softmax margin p1 - p2 is below tau (the paper's)       ask
``learned``                1 - P(asking helps | margin, entropy, length) is below tau      ask
``calibrated``             the temperature-scaled margin is below tau                      calibration
``conformal-lac``          the LAC conformal set at alpha holds more than one outcome      set_policies
``conformal-aps``          the APS conformal set at alpha holds more than one outcome      set_policies
``conformal-mondrian``     the frequency-cluster (Mondrian) LAC set, kept askable          set_policies
``conformal-clustered``    clustered conformal (Ding et al. 2023) LAC set, kept askable    set_policies
``expected-gain``          the best slot question's expected gain exceeds its threshold    gain
``execution-priced``       the risk of a wrong physical outcome exceeds lambda (CRC)       priced
``execution-priced-rcps``  the same, lambda from a 1 - delta bound (RCPS, LTT)             priced
=========================  ==============================================================  ============
"""

from __future__ import annotations

from asktoact.errors import ArtifactError
from asktoact.policy.ask import AskPolicy, LearnedPolicy, ThresholdPolicy
from asktoact.policy.calibration import CalibratedPolicy
from asktoact.policy.gain import ExpectedGainPolicy
from asktoact.policy.priced import ExecutionPricedPolicy, ExecutionPricedRCPSPolicy
from asktoact.policy.set_policies import APSPolicy, ClusteredPolicy, LACPolicy, MondrianPolicy

ASK_POLICIES: dict[str, type[AskPolicy]] = {
    cls.name: cls
    for cls in (
        ThresholdPolicy,
        LearnedPolicy,
        CalibratedPolicy,
        LACPolicy,
        APSPolicy,
        MondrianPolicy,
        ClusteredPolicy,
        ExpectedGainPolicy,
        ExecutionPricedPolicy,
        ExecutionPricedRCPSPolicy,
    )
}
"""Every ask policy by name."""
NEEDS_OUTCOMES = ("execution-priced", "execution-priced-rcps")
"""Policies that need the candidates' outcomes (command-time poses and the simulator)."""


def policy_help() -> str:
    """The names for a ``--policy`` help text, from the registry."""
    return ", ".join(ASK_POLICIES)


def make_policy(name: str) -> AskPolicy:
    """An unfitted policy of that name (its defaults); a clear error for an unknown name."""
    if name not in ASK_POLICIES:
        raise ArtifactError(f"unknown ask policy {name!r}; choose one of {policy_help()}")
    return ASK_POLICIES[name]()


def policy_from_dict(obj: object, source: str = "policy file") -> AskPolicy:
    """Rebuild a policy from its ``to_dict`` form; an :class:`ArtifactError` that names the
    problem for an unknown name or a malformed entry."""
    if not isinstance(obj, dict):
        raise ArtifactError(f"{source}: the policy entry is not an object: {obj!r:.80}")
    name = obj.get("name")
    if name not in ASK_POLICIES:
        raise ArtifactError(
            f"{source}: unknown ask policy {name!r:.40}; this version knows {policy_help()}"
        )
    try:
        return ASK_POLICIES[name].from_dict(obj)
    except KeyError as exc:
        raise ArtifactError(f"{source}: the {name} policy lacks {exc}") from None
    except (TypeError, ValueError, AttributeError) as exc:
        raise ArtifactError(f"{source}: malformed {name} policy: {exc}") from None
