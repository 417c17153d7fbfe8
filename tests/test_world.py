"""world/: rotations agree with scipy's, which they stand in for where speed matters."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from kgoal.world.rotations import angle_between


def test_angle_between_is_scipys_magnitude_of_the_relative_turn():
    rng = np.random.default_rng(7)
    for _ in range(2000):
        a = Rotation.random(random_state=rng)
        b = a * Rotation.from_rotvec(rng.normal(size=3) * rng.choice([1e-3, 0.1, 1.0, 3.0]))
        expected = (a.inv() * b).magnitude()
        assert abs(angle_between(a.as_quat(), b.as_quat()) - expected) < 1e-7
        assert abs(angle_between(a.as_quat(), -b.as_quat()) - expected) < 1e-7  # q and -q: one turn
