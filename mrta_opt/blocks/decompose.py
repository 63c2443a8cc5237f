"""Tasks split into one cluster per robot: the paper's sections 3.1 (k-means) and 3.2 (assignment).

One decomposition for every clustered method: :func:`mrta_opt.blocks.cluster.partition` splits the
tasks into capped clusters, :func:`mrta_opt.blocks.assign.assign_robots` gives the clusters to the
robots by the distance to each cluster's nearest task
(:func:`mrta_opt.blocks.assign.robot_cluster_costs`). ``clustered-ga`` then runs a GA per robot,
``clustered-mmp`` the learned dispatcher per robot, on the same partition (the paper: "clustering
time and assigning time are identical to GA with clustering").
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from mrta_opt.blocks.assign import assign_robots, robot_cluster_costs
from mrta_opt.blocks.cluster import partition
from mrta_opt.core.instance import Instance

__all__ = ["Decomposition", "decompose"]


@dataclass(frozen=True, eq=False)
class Decomposition:
    """Tasks split into clusters, at most one cluster per robot.

    Attributes
    ----------
    labels
        Cluster of each task, ``(N_t,)`` in ``[0, k)``.
    cluster_of_robot
        Cluster given to each robot, ``(N_a,)``; a permutation of ``0..N_a-1`` when ``k = N_a``,
        ``-1`` for the robots left without a cluster when ``k < N_a``.
    tasks_of_robot
        Per robot, the indices of its cluster's tasks, ascending (empty for a robot without one).
    clustering_s, assigning_s
        Seconds spent in each stage.
    """

    labels: NDArray[np.int64]
    cluster_of_robot: NDArray[np.int64]
    tasks_of_robot: tuple[NDArray[np.int64], ...]
    clustering_s: float
    assigning_s: float

    @property
    def robot_of_cluster(self) -> NDArray[np.int64]:
        """Inverse of :attr:`cluster_of_robot`: the robot of each cluster, ``-1`` for none."""
        k = max(len(self.cluster_of_robot), int(self.labels.max(initial=-1)) + 1)
        inv = np.full(k, -1, dtype=np.int64)
        given = self.cluster_of_robot >= 0
        inv[self.cluster_of_robot[given]] = np.flatnonzero(given)
        return inv

    @property
    def owner(self) -> NDArray[np.int64]:
        """The robot serving each task, ``(N_t,)``.

        Raises
        ------
        RuntimeError
            If a nonempty cluster was given to no robot (the assignment never does that).
        """
        owner = self.robot_of_cluster[self.labels]
        if (owner < 0).any():
            bad = int(np.flatnonzero(owner < 0)[0])
            raise RuntimeError(f"cluster {self.labels[bad]} of task {bad} was given to no robot")
        return owner

    @property
    def stage_times(self) -> dict[str, float]:
        """``{"clustering": ..., "assigning": ...}``, the paper's Table 2 names."""
        return {"clustering": self.clustering_s, "assigning": self.assigning_s}


def decompose(
    instance: Instance, seed: int = 0, *, n_init: int = 10, n_clusters: int | None = None
) -> Decomposition:
    """Partition ``instance``'s tasks into capped clusters and give each to one robot.

    Parameters
    ----------
    instance
        The problem; ``max_tasks_per_robot`` caps the cluster sizes.
    seed
        k-means ``random_state``.
    n_init
        k-means restarts.
    n_clusters
        ``k``, at most ``N_a``; ``None``: one per robot (``N_a``). ``clustered-mmp`` asks for
        ``min(N_a, N_t)``: with fewer tasks than robots and a binding cap on duplicate points the
        two can differ, so each method keeps the count it always had.

    Returns
    -------
    Decomposition

    Examples
    --------
    >>> from mrta_opt import uniform
    >>> d = decompose(uniform(20, 4, seed=0))
    >>> sorted(int(t) for ts in d.tasks_of_robot for t in ts) == list(range(20))
    True
    """
    k = instance.n_robots if n_clusters is None else n_clusters
    t0 = time.perf_counter()
    labels = partition(instance.tasks, k, cap=instance.max_tasks_per_robot, seed=seed,
                       n_init=n_init)
    t1 = time.perf_counter()
    cost = robot_cluster_costs(instance.robots, instance.tasks, labels, k)
    cluster_of_robot = assign_robots(cost)
    t2 = time.perf_counter()
    order = np.argsort(labels, kind="stable")
    bounds = np.searchsorted(labels[order], np.arange(k + 1))
    by_cluster = [order[bounds[c] : bounds[c + 1]].astype(np.int64) for c in range(k)]
    none = np.zeros(0, dtype=np.int64)
    tasks_of_robot = tuple(by_cluster[int(c)] if c >= 0 else none for c in cluster_of_robot)
    return Decomposition(labels, cluster_of_robot, tasks_of_robot, t1 - t0, t2 - t1)
