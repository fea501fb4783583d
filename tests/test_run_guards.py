"""Guards during a run: a non-finite state stops the run with its step and time; passes
through singularities and out-of-reach stretches keep joint velocities bounded."""

from __future__ import annotations

import numpy as np
import pytest

import feedback_ik as fik
from feedback_ik.laws import BoundLaw


class _ExplodingLaw(fik.FeedbackLaw):
    """The paper's law, until it returns NaN from the given step on (a user's broken law)."""

    name = "exploding"

    def __init__(self, from_step: int) -> None:
        self.from_step = from_step

    def bind(self, dim: int, dt: float | None = None) -> BoundLaw:
        inner, from_step = fik.PDSMCLaw().bind(dim, dt), self.from_step

        class Bound(BoundLaw):
            calls = 0

            def resolve(self, e: np.ndarray, c: np.ndarray, A: np.ndarray) -> np.ndarray:
                Bound.calls += 1
                return np.full(dim, np.nan) if Bound.calls > from_step else inner.resolve(e, c, A)

        return Bound()


def test_a_non_finite_state_stops_the_run_and_names_the_step(scara: fik.Robot) -> None:
    solver = fik.FeedbackIK(scara, fik.PositionYawTask("tool"), _ExplodingLaw(from_step=100), fik.JacobianTranspose())
    with pytest.raises(fik.NonFiniteStateError, match=r"non-finite state at step 101 \(t = 0\.101 s\)") as raised:
        solver.track(fik.PaperTrajectory(reachable=True, duration=2.0))
    assert isinstance(raised.value, fik.FeedbackIKError)


@pytest.mark.parametrize(
    ("joint_map", "bound"),
    [(fik.JacobianTranspose(), 100.0), (fik.DampedLeastSquares(), 1000.0)],
    ids=["jt", "dls"],
)
def test_singular_stretch_keeps_joint_rates_bounded(scara: fik.Robot, joint_map: fik.JointMap, bound: float) -> None:
    """The literal paper trajectory drives the SCARA's elbow into its stretched singularity
    twice; joint rates stay bounded there (J^T: about 32 rad/s at worst, in the start
    transient; DLS: about 180 rad/s, at the singularity) and nothing is NaN."""
    law = fik.PDSMCLaw() if isinstance(joint_map, fik.JacobianTranspose) else fik.ProportionalLaw()
    result = fik.FeedbackIK(scara, fik.PositionYawTask("tool"), law, joint_map).track(fik.PaperTrajectory())
    rates = np.abs(np.diff(result.q, axis=0)) / result.dt
    assert np.all(np.isfinite(rates))
    assert rates.max() < bound
    assert result.out_of_reach  # the run says where the reference was out of reach
