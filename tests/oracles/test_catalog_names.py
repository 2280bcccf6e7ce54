"""The one list of trajectory-evader names names registered trajectory evaders, and the reports use it."""

from __future__ import annotations

from skyduel.oracles import (
    TRAJECTORY_EVADERS,
    TRAJECTORY_PATH_EVADERS,
    TrajectoryEvader,
    make_policy,
    policy_entry,
)
from skyduel.policy import Role


def test_every_listed_trajectory_evader_is_a_registered_trajectory_evader() -> None:
    assert set(TRAJECTORY_PATH_EVADERS) < set(TRAJECTORY_EVADERS)
    for name in TRAJECTORY_EVADERS:
        assert policy_entry(name).role is Role.EVADER
        assert isinstance(make_policy(name, 2, None, 0), TrajectoryEvader), name


def test_the_report_table_and_the_comparison_share_the_list() -> None:
    from skyduel.reports import tables
    from skyduel.runner import cross_method

    assert tables.TRAJECTORY_EVADERS is TRAJECTORY_EVADERS
    assert cross_method.TRAJECTORY_EVADERS is TRAJECTORY_EVADERS
