"""Guards during a run: a non-finite state stops the run with its step and time; passes
through singularities and out-of-reach stretches keep joint velocities bounded."""

from __future__ import annotations

import numpy as np
import pytest

import feedback_ik as fik
from feedback_ik.exceptions import InvalidParameterError, NonFiniteStateError
from feedback_ik.laws import BoundLaw, FeedbackLaw
from feedback_ik.maps import JointMap


class _ExplodingLaw(FeedbackLaw):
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

            def axis_parameters(self) -> dict[str, np.ndarray]:
                return inner.axis_parameters()

        return Bound()


def test_a_non_finite_state_stops_the_run_and_names_the_step(scara: fik.Robot) -> None:
    solver = fik.FeedbackIK(scara, fik.PositionYawTask("tool"), _ExplodingLaw(from_step=100), fik.JacobianTranspose())
    with pytest.raises(NonFiniteStateError, match=r"non-finite state at step 101 \(t = 0\.101 s\)") as raised:
        solver.track(fik.PaperTrajectory(reachable=True, duration=2.0))
    assert isinstance(raised.value, fik.FeedbackIKError)


@pytest.mark.parametrize(
    ("joint_map", "bound"),
    [(fik.JacobianTranspose(), 100.0), (fik.DampedLeastSquares(), 1000.0)],
    ids=["jt", "dls"],
)
def test_singular_stretch_keeps_joint_rates_bounded(scara: fik.Robot, joint_map: JointMap, bound: float) -> None:
    """The literal paper trajectory drives the SCARA's elbow into its stretched singularity
    twice; joint rates stay bounded there (J^T: about 32 rad/s at worst, in the start
    transient; DLS: about 180 rad/s, at the singularity) and nothing is NaN."""
    law = fik.PDSMCLaw() if isinstance(joint_map, fik.JacobianTranspose) else fik.ProportionalLaw()
    result = fik.FeedbackIK(scara, fik.PositionYawTask("tool"), law, joint_map).track(fik.PaperTrajectory())
    rates = np.abs(np.diff(result.q, axis=0)) / result.dt
    assert np.all(np.isfinite(rates))
    assert rates.max() < bound
    assert result.out_of_reach  # the run says where the reference was out of reach


def test_a_gain_that_would_overflow_the_loop_is_refused_up_front(panda: fik.Robot) -> None:
    """A posture gain of 1e308 overflowed the first step; gains are now refused beyond 1e12."""
    with pytest.raises(InvalidParameterError, match=r"gain kp has a value of 1e\+308, larger than the 1e\+12"):
        fik.FeedbackIK(panda, fik.PositionTask(panda.end_effector), posture=fik.Posture(gain=1e308))


class _Overflowing(fik.PositionTask):
    """A user's task whose error overflows from its second evaluation on."""

    def __init__(self, frame: str) -> None:
        super().__init__(frame)
        self.calls = 0

    def error(self, context, target):
        self.calls += 1
        error = super().error(context, target)
        return error if self.calls < 2 else error * np.inf


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning", "ignore:invalid value:RuntimeWarning")
@pytest.mark.parametrize(
    ("law", "joint_map"),
    [(fik.ProportionalLaw(), fik.DampedLeastSquares()), (fik.PDSMCLaw(), fik.JacobianTranspose())],
    ids=["p-dls", "pd-smc-jt"],
)
def test_an_overflowing_task_stops_with_a_clear_error(panda: fik.Robot, law: FeedbackLaw, joint_map: JointMap) -> None:
    """A task whose error overflows mid-run: the run stops with NonFiniteStateError, never a
    raw linear-algebra error from the next step's map, in ``track`` and in the online
    controller, which then stays stopped."""
    target = panda.transform_frame_to_world(panda.home).translation + 0.01
    solver = fik.FeedbackIK(panda, _Overflowing(panda.end_effector), law, joint_map)
    with pytest.raises(
        NonFiniteStateError, match=r"^the loop produced a non-finite state at step \d \(t = 0\.00\d s\)"
    ):
        solver.track(fik.FunctionTrajectory(lambda _t: target, duration=0.05), progress=False)
    solver.task.calls = 0
    controller = fik.FeedbackController(solver)
    with pytest.raises(NonFiniteStateError, match=r"left a non-finite state"):
        for _ in range(3):
            controller.step(target)
    q, error, steps = controller.q.copy(), controller.error, controller.steps
    assert np.all(np.isfinite(q)) and (error is None or np.all(np.isfinite(error)))
    with pytest.raises(NonFiniteStateError, match=r"the controller stopped"):
        controller.step(target)
    np.testing.assert_array_equal(controller.q, q)
    assert controller.steps == steps


@pytest.mark.parametrize("task_type", [fik.PositionTask, fik.PositionYawTask])
def test_undamped_dls_at_an_exact_singularity(scara: fik.Robot, task_type: type) -> None:
    """The undamped pseudo-inverse (``max_damping = threshold = 0``) from the SCARA's
    stretched elbow (theta2 = 0, an exact singularity): the compiled step takes the
    eigenvalue route there, as the generic map does, and both give the same run."""
    q0 = scara.home.copy()
    q0[1] = 0.0
    task = task_type("tool")
    trajectory = fik.PaperTrajectory(reachable=True, duration=0.2, yaw=0.0 if task.dim == 4 else None)
    runs = [
        fik.FeedbackIK(
            scara, task, fik.ProportionalLaw(), fik.DampedLeastSquares(max_damping=0.0, threshold=0.0), compiled=c
        ).track(trajectory, q0=q0)
        for c in (True, False)
    ]
    # The undamped step off the singularity is large (theta2 jumps by 1.35 rad), which
    # scales the round-off of the two paths' different factorisations to about 1e-12.
    np.testing.assert_allclose(runs[0].q, runs[1].q, rtol=0.0, atol=1e-10)
    assert np.abs(runs[0].e[-1]).max() < 1e-8
