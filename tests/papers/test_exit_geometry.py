"""papers/amspbh/scripts/exit_geometry.py: the nearest arena face, and flights out counted on real games."""

from __future__ import annotations

import numpy as np

from tests.papers import load_script


def _script():
    """The script as a module."""
    return load_script("exit_geometry")


def test_nearest_face_names_each_wall_floor_and_ceiling():
    script = _script()
    low, high = np.array([-2.0, -2.5, 0.0]), np.array([2.0, 2.5, 2.0])
    positions = np.array([[-1.95, 0.0, 1.0], [2.1, 0.3, 1.0], [0.0, -2.4, 1.0], [0.2, 2.6, 1.0],
                          [0.0, 0.0, 0.05], [0.0, 0.0, 1.97]])
    assert script.nearest_faces(positions, low, high).tolist() == ["x-", "x+", "y-", "y+", "z-", "z+"]


def test_flights_out_add_up_to_the_outcome_counts(tmp_path):
    # A run directory needs only its config.toml (the nominal game); handcrafted names resolve as they are.
    (tmp_path / "config.toml").write_text("[game]\n")
    result = _script().exits(tmp_path, "frpn", "sidestep", 48, "evaluation", 0)
    assert sum(result["outcomes"].values()) == 48
    for role in ("pursuer", "evader"):
        record = result[f"{role}_exits"]
        assert record["count"] == result["outcomes"][f"{role}_oob"] == sum(record["faces"].values())
        assert len(record["seconds_p10_p50_p90"]) == (3 if record["count"] else 0)
