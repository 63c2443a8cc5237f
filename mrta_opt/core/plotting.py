"""Figures: a solution's routes (the paper's Figs. 3-4) and convergence against NFE (Figs. 5-6)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from mrta_opt.core.errors import InputError
from mrta_opt.core.instance import Instance
from mrta_opt.core.solution import Solution, evaluate

__all__ = ["plot_convergence", "plot_solution"]


def _axes(ax: Any) -> Any:
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6, 6))
    return ax


def plot_solution(instance: Instance, solution: Solution, ax: Any = None, *,
                  title: str | None = None) -> Any:
    """Draw each robot's route in its own colour; robots as triangles, tasks as circles.

    Parameters
    ----------
    instance, solution
        What to draw.
    ax
        A matplotlib Axes; a new figure when ``None``.
    title
        Defaults to the instance name and the total cost; with a ``travel_costs`` matrix it
        adds "travel costs from matrix" (the segments are straight, the costs are not), and
        with another metric its name.

    Returns
    -------
    matplotlib.axes.Axes

    Raises
    ------
    InputError
        Naming ``travel_costs``, for an instance without coordinates (a matrix alone).
    """
    if not instance.has_coordinates:
        raise InputError("travel_costs", "is a matrix and the instance has no coordinates; a "
                                         "plot needs robot and task positions")
    ax = _axes(ax)
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("tab20" if instance.n_robots > 10 else "tab10")
    for i, route in enumerate(solution.routes):
        color = cmap(i % cmap.N)
        start = instance.robots[i]
        pts = np.vstack([start[None, :], instance.tasks[list(route)]]) if route else start[None, :]
        if instance.return_to_start and route:
            pts = np.vstack([pts, start[None, :]])
        ax.plot(pts[:, 0], pts[:, 1], "-", color=color, lw=1.2, zorder=1)
        if route:
            ax.scatter(*instance.tasks[list(route)].T, s=22, color=color, edgecolor="k",
                       linewidths=0.4, zorder=2)
        ax.scatter([start[0]], [start[1]], marker="^", s=90, color=color, edgecolor="k",
                   zorder=3)
    if title is None:
        ev = evaluate(instance, solution)
        title = f"{instance.name or 'instance'}: total cost {ev.cost:.1f}"
        if instance.metric == "matrix":
            title += " (travel costs from matrix)"
        elif not instance.is_euclidean:
            title += f" (travel costs: {instance.metric})"
    ax.set_title(title)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    return ax


def plot_convergence(histories: dict[str, Sequence[tuple[int, float]]], ax: Any = None, *,
                     title: str = "Best total cost against fitness evaluations",
                     log_x: bool = True) -> Any:
    """Best cost against NFE, one line per labelled history (the paper's Figs. 5-6).

    ``log_x`` (default) puts NFE on a log axis: the clustered GA stops orders of magnitude
    earlier than the non-clustering GA, and a linear axis hides its whole curve.
    """
    ax = _axes(ax)
    for label, hist in histories.items():
        if len(hist):
            h = np.asarray(hist, dtype=float)
            ax.step(np.maximum(h[:, 0], 1), h[:, 1], where="post", label=label)
    if log_x:
        ax.set_xscale("log")
    ax.set_xlabel("number of fitness evaluations (NFE)")
    ax.set_ylabel("total cost")
    ax.set_title(title)
    if histories:
        ax.legend()
    return ax
