"""The expert: a hidden utility over (distance, size, health), run through the same dispatcher.

``u*(r, k) = theta* . phi(r, k) + eps`` with ``theta* = (6, 1, 1)`` (closer, bigger, healthier
first) and ``eps ~ Gumbel(0, tau)`` i.i.d. per candidate. Because the expert dispatches with
:func:`~mrta_opt.blocks.imitation.dispatch.plan`, the noise-free expert (``tau = 0``) is exactly
realisable by the learner: ``w = theta*`` reproduces every decision.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from mrta_opt.blocks.imitation.dispatch import Decisions, Plan, plan
from mrta_opt.blocks.imitation.features import check_weights
from mrta_opt.blocks.imitation.scenario import fire_instance
from mrta_opt.core.errors import InputError
from mrta_opt.core.instance import Instance

__all__ = ["THETA_STAR", "Demonstration", "Expert", "demonstrate", "make_demonstrations"]

#: The hidden expert weights, in FEATURE_NAMES order (neg_distance, size, health).
THETA_STAR: tuple[float, float, float] = (6.0, 1.0, 1.0)


@dataclass(frozen=True)
class Expert:
    """The demonstrator's parameters.

    Parameters
    ----------
    theta
        Utility weights, in :data:`~mrta_opt.blocks.imitation.features.FEATURE_NAMES` order.
    tau
        Gumbel noise scale per candidate bid (0: a deterministic, exactly realisable expert).
    """

    theta: tuple[float, ...] = THETA_STAR
    tau: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "theta", tuple(check_weights(self.theta, "theta").tolist()))
        if isinstance(self.tau, bool) or not (
            isinstance(self.tau, int | float) and math.isfinite(self.tau) and self.tau >= 0
        ):
            raise InputError("tau", f"is {self.tau!r}; expected a number >= 0")


@dataclass(frozen=True, eq=False)
class Demonstration:
    """One expert rollout on one instance: the training example of MMP.

    Attributes
    ----------
    instance
        The fire instance.
    plan
        The expert's rollout, with its recorded decisions.
    """

    instance: Instance
    plan: Plan = field(repr=False)

    @property
    def decisions(self) -> Decisions:
        """The expert's decisions (state, candidates, choice) in order."""
        assert self.plan.decisions is not None
        return self.plan.decisions


def demonstrate(instance: Instance, expert: Expert | None = None,
                rng: np.random.Generator | None = None) -> Demonstration:
    """Roll the expert out on ``instance`` and record every decision.

    Parameters
    ----------
    instance
        A fire instance.
    expert
        Defaults to the noise-free ``Expert()``.
    rng
        Generator for the noise; required when ``expert.tau > 0``.
    """
    expert = expert if expert is not None else Expert()
    p = plan(instance, np.asarray(expert.theta), record=True, tau=expert.tau, rng=rng)
    return Demonstration(instance, p)


def make_demonstrations(
    n: int,
    n_tasks: int = 20,
    n_robots: int = 4,
    seed: int | Sequence[int] = 0,
    *,
    expert: Expert | None = None,
    max_tasks_per_robot: int | None = None,
) -> list[Demonstration]:
    """``n`` seeded fire instances and the expert's demonstration on each.

    Instance ``i`` and its noise come from two streams spawned from child ``i`` of
    ``np.random.SeedSequence(seed)``, so demonstration ``i`` does not depend on ``n``. Held-out
    sets use a different ``seed`` (the evaluation uses ``(seed, 1)``; training uses ``seed``).

    Parameters
    ----------
    n
        Number of demonstrations.
    n_tasks, n_robots
        Size of each instance.
    seed
        Entropy of the SeedSequence (an int or a tuple of ints).
    expert
        Defaults to the noise-free ``Expert()``.
    max_tasks_per_robot
        The cap of each instance (``None`` by default).
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise InputError("n_demos", f"is {n!r}; expected a whole number >= 1")
    expert = expert if expert is not None else Expert()
    out = []
    for i, child in enumerate(np.random.SeedSequence(seed).spawn(n)):
        inst_ss, noise_ss = child.spawn(2)
        inst = fire_instance(n_tasks, n_robots, np.random.default_rng(inst_ss),
                             max_tasks_per_robot=max_tasks_per_robot,
                             name=f"fire-demo-{n_tasks}x{n_robots}-{seed}-{i}")
        out.append(demonstrate(inst, expert, np.random.default_rng(noise_ss)))
    return out

