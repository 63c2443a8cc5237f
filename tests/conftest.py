"""Small shared instances for the tests."""

from __future__ import annotations

import pytest

from mrta_opt import Instance, paper_case, uniform


@pytest.fixture(scope="session")
def case1() -> Instance:
    """The paper's Table 1 case 1 (20 tasks, 4 robots), seed 0, default cap."""
    return paper_case(1, 0)


@pytest.fixture(scope="session")
def tiny() -> Instance:
    """7 tasks, 2 robots, cap 4: small enough for brute force."""
    return uniform(7, 2, seed=3, max_tasks_per_robot=4)


@pytest.fixture(scope="session")
def line() -> Instance:
    """One robot at the origin and three tasks on the x axis, hand-checkable."""
    return Instance(robots=[[0.0, 0.0]], tasks=[[1.0, 0.0], [3.0, 0.0], [2.0, 0.0]])
