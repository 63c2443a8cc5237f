"""Training the MMP weights on expert demonstrations (docs/MMP.md section 3).

The defaults: 10 noise-free demonstrations of 20 buildings and 4 robots (200 decisions), the
estimator's default settings. Training is deterministic: the same configuration gives the same
weights. ``python -m mrta_opt train-mmp`` (:mod:`mrta_opt.experiments.train_mmp`) saves them to
``mrta_opt/models/mmp_weights.json``, which the ``mmp`` and ``clustered-mmp`` methods load by
default.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mrta_opt.blocks.imitation.expert import THETA_STAR, Expert, make_demonstrations
from mrta_opt.blocks.imitation.mmp import MaxMarginPlanner
from mrta_opt.blocks.imitation.weights import LearnedWeights
from mrta_opt.core.errors import InputError

__all__ = ["TrainConfig", "train"]


@dataclass(frozen=True)
class TrainConfig:
    """What to train on.

    Parameters
    ----------
    n_demos
        Training demonstrations (instances).
    n_tasks, n_robots
        Size of each training instance.
    seed
        Entropy of the demonstrations' SeedSequence.
    tau
        The expert's Gumbel noise scale.
    max_epochs, lam, loss_scale, step0
        Passed to :class:`~mrta_opt.blocks.imitation.mmp.MaxMarginPlanner`.
    """

    n_demos: int = 10
    n_tasks: int = 20
    n_robots: int = 4
    seed: int = 0
    tau: float = 0.0
    max_epochs: int = 500
    lam: float = 1e-3
    loss_scale: float = 0.02
    step0: float = 1.0

    def __post_init__(self) -> None:
        for name, low in (("n_demos", 1), ("n_tasks", 1), ("n_robots", 1), ("seed", 0),
                          ("max_epochs", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise InputError(name, f"is {v!r}; expected a whole number >= {low}")
        Expert(tau=self.tau)  # validates tau


def train(config: TrainConfig | None = None) -> tuple[MaxMarginPlanner, LearnedWeights]:
    """Make the demonstrations, fit the estimator, and describe the result.

    Returns
    -------
    estimator, learned
        The fitted :class:`~mrta_opt.blocks.imitation.mmp.MaxMarginPlanner` and the
        :class:`~mrta_opt.blocks.imitation.weights.LearnedWeights` to save.
    """
    cfg = config if config is not None else TrainConfig()
    expert = Expert(tau=cfg.tau)
    demos = make_demonstrations(cfg.n_demos, cfg.n_tasks, cfg.n_robots, cfg.seed, expert=expert)
    est = MaxMarginPlanner(max_epochs=cfg.max_epochs, lam=cfg.lam, loss_scale=cfg.loss_scale,
                           step0=cfg.step0)
    est.fit(demos)
    w = est.weights_
    theta = np.asarray(THETA_STAR)
    cos = float(w @ theta / (np.linalg.norm(w) * np.linalg.norm(theta))) if w.any() else 0.0
    training = {
        "n_demos": cfg.n_demos,
        "n_tasks": cfg.n_tasks,
        "n_robots": cfg.n_robots,
        "n_decisions": est.n_decisions_,
        "demo_seed": cfg.seed,
        "expert_theta": list(expert.theta),
        "expert_tau": cfg.tau,
        "n_iter": est.n_iter_,
        "converged": est.converged_,
        "train_objective": est.train_objective_,
        "train_agreement": est.score(demos),
        "cosine_to_expert": cos,
    }
    params = {k: v for k, v in est.get_params().items() if k != "features"}
    learned = LearnedWeights(w.copy(), cfg.seed, training, params)
    return est, learned
