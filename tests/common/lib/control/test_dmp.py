"""Dynamic movement primitives and the shipped demonstrations."""

from __future__ import annotations

import numpy as np
import pytest

from common.contracts.errors import ValidationFailedError
from common.lib.control.demos import DEMO_DIR, DEMO_NAMES, LETTERS, demo, fitted
from common.lib.control.demos.generate import build, render
from common.lib.control.dmp import DMP, similarity
from common.lib.geometry import rotation_about


def at_demo_times(rollout, n: int) -> np.ndarray:
    return np.array([rollout.sample(t)[0] for t in np.linspace(0.0, rollout.time_s[-1], n)])


def test_a_spiral_and_every_letter_are_shipped():
    assert ("spiral", *(f"letter_{c}" for c in LETTERS)) == DEMO_NAMES
    assert len(LETTERS) == 26
    for name in DEMO_NAMES:
        points = demo(name)
        assert points.shape[1] == 2 and points.shape[0] >= 100
        np.testing.assert_allclose(points[1] - points[0], 0.0, atol=1e-3)  # starts at rest


def test_the_committed_demo_files_are_what_the_generator_writes():
    for name, content in build().items():
        assert (DEMO_DIR / name).read_text() == render(content), f"regenerate {name}"


@pytest.mark.parametrize("name", DEMO_NAMES)
def test_each_fitted_primitive_reproduces_its_demonstration(name):
    points = demo(name)
    reproduced = at_demo_times(fitted(name).reproduce(), len(points))
    assert np.max(np.linalg.norm(reproduced - points, axis=1)) < 0.004  # of a unit-sized shape


def test_a_primitive_reproduces_at_a_new_position_orientation_scale_and_duration():
    primitive = fitted("letter_S")
    points = demo("letter_S")
    turn = rotation_about(np.array([0, 0, 1.0]), 2.2)[:2, :2]
    transform = similarity(turn, 0.07)
    offset = np.array([0.4, -0.2])
    rollout = primitive.rollout(
        transform @ primitive.demo_start + offset,
        transform @ primitive.demo_goal + offset,
        duration_s=5.0,
        transform=transform,
    )
    expected = points @ transform.T + offset
    assert rollout.time_s[-1] == pytest.approx(5.0)
    assert np.max(np.linalg.norm(at_demo_times(rollout, len(points)) - expected, axis=1)) < 3e-4


def test_from_another_start_the_primitive_still_ends_on_its_goal():
    primitive = fitted("spiral")
    goal = np.array([0.05, 0.0])
    rollout = primitive.rollout(np.array([0.01, -0.02]), goal, 4.0, similarity(np.eye(2), 0.05))
    np.testing.assert_allclose(rollout.position[-1], goal, atol=5e-4)
    np.testing.assert_allclose(rollout.velocity[0], 0.0)
    position, velocity = rollout.sample(10.0)
    np.testing.assert_allclose(position, rollout.position[-1])
    np.testing.assert_allclose(velocity, 0.0)


def test_bad_demonstrations_and_durations_are_refused():
    with pytest.raises(ValidationFailedError, match="n ≥ 10"):
        DMP.fit(np.zeros((5, 2)))
    with pytest.raises(ValidationFailedError, match="finite"):
        DMP.fit(np.full((20, 2), np.nan))
    with pytest.raises(ValidationFailedError, match="duration must be > 0"):
        fitted("spiral").rollout(np.zeros(2), np.ones(2), 0.0)
    with pytest.raises(ValidationFailedError, match="unknown demonstration 'letter_AA'"):
        demo("letter_AA")
