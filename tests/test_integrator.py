"""The discrete feedback loop: the paper's SCARA figures, convergence to the continuous
loop, stability, limits and the literal (partly unreachable) trajectory."""

from __future__ import annotations

import itertools
import re
import warnings

import numpy as np
import pinocchio as pin
import pytest

import feedback_ik as fik
from feedback_ik.continuous import continuous_loop
from feedback_ik.kinematics import KinematicsContext
from feedback_ik.laws import FeedbackLaw
from feedback_ik.maps import JointMap
from feedback_ik.results import TrackingResult
from feedback_ik.tasks import Task
from feedback_ik.trajectories import PoseCoordinatesTrajectory, PoseTrajectory, Trajectory


def context_at(robot: fik.Robot, q: np.ndarray, frame: str) -> KinematicsContext:
    """The kinematics context a task reads, at ``q``."""
    context = KinematicsContext(robot, [frame])
    context.update(q)
    return context


def count_numpy_steps(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """From now on, the steps ``k`` that the numpy step takes, in a list."""
    numpy_steps: list[int] = []
    increment = fik.stepper.Stepper.increment

    def counted(self, q, k, *args):  # type: ignore[no-untyped-def]
        numpy_steps.append(k)
        return increment(self, q, k, *args)

    monkeypatch.setattr(fik.stepper.Stepper, "increment", counted)
    return numpy_steps


@pytest.fixture(scope="module")
def paper_runs(scara: fik.Robot) -> dict[str, TrackingResult]:
    """The paper's experiment (gains, J^T map, dt = 1 ms, 10 s), on both trajectories."""
    solver = fik.FeedbackIK(scara, fik.PositionYawTask("tool"), fik.PDSMCLaw(), fik.JacobianTranspose(), dt=1e-3)
    return {
        "reachable": solver.track(fik.PaperTrajectory(reachable=True)),
        "literal": solver.track(fik.PaperTrajectory(reachable=False)),
    }


def test_paper_run_has_10001_samples(paper_runs: dict[str, TrackingResult]) -> None:
    result = paper_runs["reachable"]
    assert result.steps == 10001
    assert result.t[-1] == pytest.approx(10.0)


def test_table2_reachable_variant_beats_bounds(paper_runs: dict[str, TrackingResult]) -> None:
    """Issue bounds: IAE x, y <= 1e-4 and z <= 1e-5 (the paper reports 0.0014, 0.0020, ~0)."""
    iae = paper_runs["reachable"].iae
    assert iae[0] <= 1e-4
    assert iae[1] <= 1e-4
    assert iae[2] <= 1e-5
    assert np.all(np.isfinite(paper_runs["reachable"].q))


def test_literal_trajectory_out_of_reach_intervals(paper_runs: dict[str, TrackingResult]) -> None:
    intervals = paper_runs["literal"].out_of_reach
    assert len(intervals) == 2
    (a0, b0), (a1, b1) = intervals
    assert a0 == pytest.approx(0.0, abs=1e-3) and b0 == pytest.approx(0.966, abs=2e-3)
    assert a1 == pytest.approx(5.276, abs=2e-3) and b1 == pytest.approx(7.249, abs=2e-3)
    # The radial shortfall alone integrates to about 0.106 over the run.
    assert paper_runs["literal"].reach_lower_bound == pytest.approx(0.106, abs=2e-3)


def test_literal_trajectory_stays_near_reach_and_recovers(paper_runs: dict[str, TrackingResult]) -> None:
    """No NaN; the error against the reference projected onto the workspace stays <= 0.1,
    and within 0.2 s of re-entering the workspace it is back below 1e-4."""
    result = paper_runs["literal"]
    assert np.all(np.isfinite(result.q)) and np.all(np.isfinite(result.e))
    projected = result.projected_error
    assert projected.max() <= 0.1
    for _, end in result.out_of_reach:
        if end >= result.t[-1] - 1e-9:
            continue
        next_starts = [start for start, _ in result.out_of_reach if start > end]
        window_end = min(next_starts) if next_starts else result.t[-1]
        window = (result.t >= end + 0.2) & (result.t < window_end)
        assert window.any()
        assert projected[window].max() < 1e-4


def test_joint_limits_hold_on_literal_trajectory(scara: fik.Robot, paper_runs: dict[str, TrackingResult]) -> None:
    q = paper_runs["literal"].q
    assert np.all(q >= scara.lower_limits - 1e-12)
    assert np.all(q <= scara.upper_limits + 1e-12)


@pytest.fixture(scope="module")
def oracle_run(scara: fik.Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The continuous loop by RK4 at dt = 1e-5 s over 1 s, from an offset start so that the
    transient (through the saturated, outside-the-layer regime) is compared too."""
    q0 = scara.home + np.array([0.02, -0.03, 0.01, 0.02])
    return continuous_loop(
        scara,
        fik.PositionYawTask("tool"),
        fik.PDSMCLaw(),
        fik.JacobianTranspose(),
        fik.PaperTrajectory(reachable=True, duration=1.0),
        q0,
        dt=1e-5,
        sample_every=50,
    )


def test_discrete_loop_converges_to_continuous_loop(scara: fik.Robot, oracle_run) -> None:
    """At dt = 4, 2, 1, 0.5 ms the max difference in e falls at least in proportion to dt."""
    t_ref, _, e_ref = oracle_run
    q0 = scara.home + np.array([0.02, -0.03, 0.01, 0.02])
    trajectory = fik.PaperTrajectory(reachable=True, duration=1.0)
    differences = []
    for dt in (4e-3, 2e-3, 1e-3, 5e-4):
        result = fik.FeedbackIK(scara, fik.PositionYawTask("tool"), dt=dt).track(trajectory, q0)
        stride = round(dt / (t_ref[1] - t_ref[0]))
        reference = e_ref[::stride]
        assert reference.shape == result.e.shape
        np.testing.assert_allclose(t_ref[::stride], result.t, atol=1e-12)
        differences.append(float(np.abs(result.e - reference).max()))
    for coarse, fine in itertools.pairwise(differences):
        assert fine <= 0.5 * coarse, differences
    # The scheme is second order: at 1 ms it is within a few microns of the continuous loop
    # even through a 3 cm transient.
    assert differences[2] < 1e-5, differences


def test_oracle_itself_converges(oracle_run) -> None:
    """Sanity of the oracle: the transient decays to the loop's tiny steady error."""
    _, _, e_ref = oracle_run
    assert np.abs(e_ref[0]).max() > 1e-2
    assert np.abs(e_ref[-1]).max() < 1e-5


@pytest.mark.parametrize("dt", [1e-3, 4e-3, 1e-2, 2e-2])
def test_stable_at_paper_gains_and_larger_steps(scara: fik.Robot, dt: float) -> None:
    """The paper's gains at dt up to 20 ms: no divergence, the error converges."""
    q0 = scara.home + np.array([0.05, -0.05, 0.05, 0.1])
    result = fik.FeedbackIK(scara, fik.PositionYawTask("tool"), dt=dt).track(
        fik.PaperTrajectory(reachable=True, duration=2.0), q0
    )
    assert np.all(np.isfinite(result.e))
    late = result.t > 1.0
    assert np.abs(result.e[late]).max() < 1e-3
    assert np.abs(result.e[-1]).max() < np.abs(result.e[0]).max() * 1e-2


@pytest.mark.parametrize(
    ("law", "joint_map"),
    [
        (fik.PDSMCLaw(), fik.JacobianTranspose()),
        (fik.PDSMCLaw(), fik.DampedLeastSquares()),
        (fik.PDLaw(), fik.JacobianTranspose()),
        (fik.PDLaw(), fik.DampedLeastSquares()),
        (fik.ProportionalLaw(), fik.JacobianTranspose()),
        (fik.ProportionalLaw(), fik.DampedLeastSquares()),
    ],
    ids=lambda value: value.name,
)
def test_every_law_with_every_map_converges(scara: fik.Robot, law: FeedbackLaw, joint_map: JointMap) -> None:
    """Regulation to a fixed target: the error shrinks from a 5 cm / 0.1 rad offset, never
    grows, and is down by 1e3 within 1 s."""
    task = fik.PositionYawTask("tool")
    target = task.coordinates(context_at(scara, scara.home, task.frame))
    q0 = scara.home + np.array([0.05, -0.05, 0.05, 0.1])
    trajectory = fik.FunctionTrajectory(lambda t: target, duration=1.5, velocity=lambda t: np.zeros(4))
    result = fik.FeedbackIK(scara, task, law, joint_map, dt=1e-3).track(trajectory, q0)
    norms = np.linalg.norm(result.e, axis=1)
    assert np.all(np.diff(norms) <= 1e-12)
    assert norms[result.t >= 1.0].max() < 1e-3 * norms[0]
    assert np.all(result.q >= scara.lower_limits - 1e-12) and np.all(result.q <= scara.upper_limits + 1e-12)


def test_satisfied_task_stays_put(scara: fik.Robot) -> None:
    """A constant reference already met gives zero velocity: the joints do not move."""
    target = fik.PositionYawTask("tool").coordinates(context_at(scara, scara.home, "tool"))
    trajectory = fik.FunctionTrajectory(lambda t: target, duration=0.2, velocity=lambda t: np.zeros(4))
    result = fik.FeedbackIK(scara, fik.PositionYawTask("tool"), dt=1e-3).track(trajectory)
    assert np.abs(result.q - scara.home).max() < 1e-12
    assert np.abs(result.e).max() < 1e-12


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_pose_tracking_on_stock_arms(name: str, request: pytest.FixtureRequest) -> None:
    """The same loop, unchanged, tracks a full SE3 circle on 6- and 7-DOF arms."""
    robot: fik.Robot = request.getfixturevalue(name)
    start = robot.transform_frame_to_world(robot.home)
    trajectory = fik.CirclePoseTrajectory(start, radius=0.05, period=2.0, duration=2.0)
    result = fik.FeedbackIK(robot, fik.PoseTask(robot.end_effector), dt=1e-3).track(trajectory)
    assert np.all(np.isfinite(result.e))
    assert np.abs(result.e).max() < 1e-5
    assert np.all(result.q >= robot.lower_limits - 1e-12) and np.all(result.q <= robot.upper_limits + 1e-12)


def test_arbitrary_urdf_string_tracks_position(scara: fik.Robot) -> None:
    """Any URDF, passed as a string, goes through the same code path."""
    robot = fik.load_urdf(scara.urdf_xml, end_effector="tool", home=scara.home)
    result = fik.track(robot, fik.PositionTask("tool"), fik.PaperTrajectory(reachable=True, yaw=None, duration=1.0))
    assert result.iae.max() < 1e-5


@pytest.mark.parametrize("reachable", [True, False], ids=["reachable", "literal"])
def test_compiled_step_matches_generic_step(scara: fik.Robot, reachable: bool) -> None:
    """The compiled fast path (numba) and the generic numpy path give the same run.

    To round-off on the reachable variant. On the literal trajectory the arm is driven into
    its stretched-elbow singularity (theta2 -> 1e-9) and leaves it on whichever side
    round-off picks, which amplifies the last-bit differences of the two Cholesky solves to
    about 1e-8 rad, then no further."""
    pytest.importorskip("numba", reason="the compiled step needs numba (the 'fast' extra)")
    trajectory = fik.PaperTrajectory(reachable=reachable, duration=3.0)
    runs = [
        fik.FeedbackIK(scara, fik.PositionYawTask("tool"), compiled=compiled).track(trajectory)
        for compiled in (True, False)
    ]
    tolerance = 1e-11 if reachable else 1e-7
    np.testing.assert_allclose(runs[0].q, runs[1].q, rtol=0.0, atol=tolerance)
    np.testing.assert_allclose(runs[0].e, runs[1].e, rtol=0.0, atol=tolerance)
    assert runs[0].solver_iterations == runs[1].solver_iterations  # the compiled Newton's, counted as numpy's


def test_the_compiled_run_changes_the_laws_piece_itself(scara: fik.Robot, monkeypatch: pytest.MonkeyPatch) -> None:
    """Where the PD+SMC solution leaves its piece (the layer entered or left on an axis, here
    where the literal paper target goes out of reach and comes back), the compiled run takes
    the step with its own Newton (the pose steps share it): no step goes to numpy, and the run
    is the numpy run, with its Newton iteration count."""
    pytest.importorskip("numba", reason="the compiled step needs numba (the 'fast' extra)")
    trajectory = fik.PaperTrajectory(reachable=False, duration=8.0)
    solvers = [fik.FeedbackIK(scara, fik.PositionYawTask("tool"), compiled=compiled) for compiled in (True, False)]
    generic = solvers[1].track(trajectory, progress=False)
    numpy_steps = count_numpy_steps(monkeypatch)
    compiled = solvers[0].track(trajectory, progress=False)
    assert numpy_steps == []
    assert compiled.solver_iterations == generic.solver_iterations >= compiled.steps - 1 + 8  # 8 piece changes
    np.testing.assert_allclose(compiled.q, generic.q, rtol=0.0, atol=1e-7)  # as the literal run above


@pytest.mark.parametrize("name", ["ur5", "panda", "kinova"])
def test_compiled_pose_step_matches_generic_step(name: str, request: pytest.FixtureRequest) -> None:
    """The compiled pose step (with the Panda's null-space posture) gives the generic run;
    on the Kinova, whose continuous joints Pinocchio integrates, too."""
    pytest.importorskip("numba", reason="the compiled step needs numba (the 'fast' extra)")
    robot: fik.Robot = request.getfixturevalue(name)
    trajectory = fik.se3_test_path(robot, duration=2.0)
    solvers = [fik.FeedbackIK(robot, fik.PoseTask(robot.end_effector), compiled=c) for c in (True, False)]
    assert solvers[0].uses_compiled_step and not solvers[1].uses_compiled_step
    assert (solvers[0].active_posture is not None) == (robot.nv > 6)
    runs = [solver.track(trajectory) for solver in solvers]
    np.testing.assert_allclose(runs[0].q, runs[1].q, rtol=0.0, atol=1e-11)
    np.testing.assert_allclose(runs[0].e, runs[1].e, rtol=0.0, atol=1e-11)
    assert runs[0].solver_iterations == runs[1].solver_iterations  # the Newton's, counted alike


@pytest.mark.parametrize("velocity_limits", [False, True], ids=["free", "velocity-limited"])
@pytest.mark.parametrize("name", ["ur5", "panda", "kinova"])
def test_compiled_dls_pose_step_matches_generic_step(
    name: str, velocity_limits: bool, request: pytest.FixtureRequest
) -> None:
    """The compiled P + DLS pose step gives the generic run, from a start 0.05 rad away.

    The UR5 and the Panda (with its posture) are plain-vector configurations, which the
    compiled step integrates and clamps itself; the Kinova's continuous joints (nq 9, nv 6)
    leave that to Pinocchio's integrate. With velocity limits the first steps are scaled
    down, which the test checks happens."""
    pytest.importorskip("numba", reason="the compiled step needs numba (the 'fast' extra)")
    robot: fik.Robot = request.getfixturevalue(name)
    trajectory = fik.se3_test_path(robot, duration=1.0)
    q0 = pin.integrate(robot.model, robot.home, np.full(robot.nv, 0.05))
    solvers = [
        fik.FeedbackIK(
            robot,
            fik.PoseTask(robot.end_effector),
            fik.ProportionalLaw(),
            fik.DampedLeastSquares(),
            compiled=compiled,
            velocity_limits=velocity_limits,
        )
        for compiled in (True, False)
    ]
    assert solvers[0].uses_compiled_step and not solvers[1].uses_compiled_step
    runs = [solver.track(trajectory, q0=q0) for solver in solvers]
    np.testing.assert_allclose(runs[0].q, runs[1].q, rtol=0.0, atol=1e-11)
    np.testing.assert_allclose(runs[0].e, runs[1].e, rtol=0.0, atol=1e-11)
    assert runs[0].solver_iterations == runs[1].solver_iterations  # the Newton's, counted alike
    assert runs[0].position_iae.max() < 1e-3
    q = runs[0].q
    rates = np.array([pin.difference(robot.model, a, b) for a, b in itertools.pairwise(q)]) / solvers[0].dt
    if velocity_limits:
        limit = np.asarray(robot.model.velocityLimit)
        assert np.isclose(np.abs(rates[0] / limit).max(), 1.0)  # the first step is scaled
        assert np.all(np.abs(rates) <= limit * (1.0 + 1e-9))
    else:
        assert np.abs(rates[0]).max() > 5.0  # unlimited, the first step is fast


def test_compiled_dls_pose_step_holds_a_joint_on_its_limit(ur5: fik.Robot) -> None:
    """The UR5 with its elbow limited to 0.1 rad above home, and a pose target that needs the
    elbow 0.3 rad above: the elbow reaches its limit and is held there, where the compiled
    step declines and the generic one takes the step; the two paths give the same run."""
    pytest.importorskip("numba", reason="the compiled step needs numba (the 'fast' extra)")
    elbow = ur5.joint_names.index("elbow_joint")
    upper = float(ur5.home[elbow] + 0.1)
    xml = re.sub(
        r'(<joint name="elbow_joint".*?<limit [^>]*upper=")[^"]*(")', rf"\g<1>{upper!r}\g<2>", ur5.urdf_xml, flags=re.S
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fik.FeedbackIKWarning)  # meshes are not needed here
        robot = fik.load_urdf(xml, end_effector=ur5.end_effector, home=ur5.home)
    assert robot.upper_limits[elbow] == upper
    q_target = ur5.home.copy()
    q_target[elbow] += 0.3
    pose = robot.transform_frame_to_world(q_target)
    target = fik.PoseFunctionTrajectory(lambda _t: pose, duration=0.5, name="beyond-the-elbow-limit")
    solvers = [
        fik.FeedbackIK(
            robot, fik.PoseTask(robot.end_effector), fik.ProportionalLaw(), fik.DampedLeastSquares(), compiled=c
        )
        for c in (True, False)
    ]
    assert solvers[0].uses_compiled_step
    runs = [solver.track(target) for solver in solvers]
    assert (runs[0].q[:, elbow] == upper).sum() > 100
    assert runs[0].q[:, elbow].max() <= upper
    np.testing.assert_allclose(runs[0].q, runs[1].q, rtol=0.0, atol=1e-11)
    np.testing.assert_allclose(runs[0].e, runs[1].e, rtol=0.0, atol=1e-11)
    assert runs[0].solver_iterations == runs[1].solver_iterations  # the Newton's, counted alike


@pytest.mark.parametrize(
    ("name", "task_type", "law", "joint_map", "kind"),
    [
        ("ur5", fik.PositionTask, fik.PDSMCLaw(), fik.JacobianTranspose(), "vector"),
        ("panda", fik.PositionYawTask, fik.PDSMCLaw(), fik.JacobianTranspose(), "vector"),
        ("ur5", fik.PositionTask, fik.ProportionalLaw(), fik.DampedLeastSquares(), "vector-dls"),
        ("panda", fik.PositionYawTask, fik.PDLaw(), fik.DampedLeastSquares(), "vector-dls"),
        ("kinova", fik.PositionYawTask, fik.ProportionalLaw(), fik.DampedLeastSquares(), "vector-dls"),
        ("scara", fik.PositionYawTask, fik.ProportionalLaw(), fik.DampedLeastSquares(), "vector-dls"),
    ],
    ids=["ur5-jt", "panda-yaw-jt", "ur5-dls", "panda-yaw-pd-dls", "kinova-yaw-dls", "scara-dls"],
)
def test_compiled_vector_steps_match_generic_step(
    name: str, task_type: type, law: FeedbackLaw, joint_map: JointMap, kind: str, request: pytest.FixtureRequest
) -> None:
    """The compiled position and position + yaw steps, with the null-space posture on the
    redundant arms (every arm here but the SCARA), give the generic run from a start 0.05 rad
    away; the Kinova's continuous joints leave the integration to Pinocchio."""
    pytest.importorskip("numba", reason="the compiled step needs numba (the 'fast' extra)")
    robot: fik.Robot = request.getfixturevalue(name)
    task = task_type(robot.end_effector)
    if name == "scara":
        trajectory: Trajectory = fik.PaperTrajectory(reachable=True, duration=2.0)
    else:
        trajectory = PoseCoordinatesTrajectory(
            fik.se3_test_path(robot, duration=1.0), yaw=task_type is fik.PositionYawTask
        )
    q0 = pin.integrate(robot.model, robot.home, np.full(robot.nv, 0.05))
    solvers = [fik.FeedbackIK(robot, task, law, joint_map, compiled=compiled) for compiled in (True, False)]
    assert solvers[0].compiled_kind == kind and not solvers[1].uses_compiled_step
    assert (solvers[0].active_posture is not None) == (name != "scara")
    runs = [solver.track(trajectory, q0=q0) for solver in solvers]
    np.testing.assert_allclose(runs[0].q, runs[1].q, rtol=0.0, atol=1e-11)
    np.testing.assert_allclose(runs[0].e, runs[1].e, rtol=0.0, atol=1e-11)
    assert runs[0].solver_iterations == runs[1].solver_iterations  # the Newton's, counted alike
    assert np.abs(runs[0].e[-100:]).max() < 1e-4


@pytest.mark.parametrize("name", ["ur5", "kinova"])
def test_compiled_vector_steps_with_limits_and_a_given_posture(name: str, request: pytest.FixtureRequest) -> None:
    """P + DLS and PD+SMC + J^T on a position task, with the URDF velocity limits and a
    posture toward a given configuration, from a start 0.3 rad away (so that the first steps
    are scaled down): the compiled steps give the generic run."""
    pytest.importorskip("numba", reason="the compiled step needs numba (the 'fast' extra)")
    robot: fik.Robot = request.getfixturevalue(name)
    trajectory = PoseCoordinatesTrajectory(fik.se3_test_path(robot, duration=1.0))
    q0 = pin.integrate(robot.model, robot.home, np.full(robot.nv, 0.3))
    posture = fik.Posture(gain=2.0, configuration=pin.integrate(robot.model, robot.home, np.full(robot.nv, -0.1)))
    for law, joint_map in (
        (fik.ProportionalLaw(), fik.DampedLeastSquares()),
        (fik.PDSMCLaw(), fik.JacobianTranspose()),
    ):
        solvers = [
            fik.FeedbackIK(
                robot,
                fik.PositionTask(robot.end_effector),
                law,
                joint_map,
                compiled=compiled,
                posture=posture,
                velocity_limits=True,
            )
            for compiled in (True, False)
        ]
        assert solvers[0].uses_compiled_step
        runs = [solver.track(trajectory, q0=q0) for solver in solvers]
        np.testing.assert_allclose(runs[0].q, runs[1].q, rtol=0.0, atol=1e-11)
        np.testing.assert_allclose(runs[0].e, runs[1].e, rtol=0.0, atol=1e-11)
        assert runs[0].solver_iterations == runs[1].solver_iterations  # the Newton's, counted alike
        first_rate = pin.difference(robot.model, runs[0].q[0], runs[0].q[1]) / solvers[0].dt
        assert np.isclose(np.abs(first_rate / robot.model.velocityLimit).max(), 1.0)  # scaled down


def test_a_run_does_not_depend_on_the_runs_before_it(scara: fik.Robot) -> None:
    """The PD+SMC law warm-starts its Newton from the last piece; each run starts afresh, so
    the same solver gives the same run, bit for bit, with the same iteration count."""
    solver = fik.FeedbackIK(scara, fik.PositionYawTask("tool"))
    runs = [solver.track(fik.PaperTrajectory(reachable=False, duration=1.5)) for _ in range(2)]
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    assert runs[0].solver_iterations == runs[1].solver_iterations


def test_compiled_dls_step_through_the_scara_singularity(scara: fik.Robot) -> None:
    """P + DLS on the literal paper trajectory, whose target is out of reach until
    t = 0.966 s: the arm stretches into its elbow singularity, where the damping grows and
    the elbow chatters about theta2 = 0. There the last-bit differences of the two paths
    grow (to about 5e-2 rad by t = 0.1 s), as any chaotic motion amplifies them. Once the
    target is back in reach the elbow leaves theta2 = 0 along the unstable direction of the
    singular point, whose growth (about 10x per 10 ms) amplifies the paths' last-bit
    differences once more, by as much as the elbow was close to 0 (here 1e-16 to 5e-11 by
    t = 1.05 s). Once the loop has converged on the target (|e| < 1e-4 from then on, by t = 1.2 s), both
    paths are on the same run again, to round-off."""
    pytest.importorskip("numba", reason="the compiled step needs numba (the 'fast' extra)")
    trajectory = fik.PaperTrajectory(reachable=False, duration=2.0)
    runs = [
        fik.FeedbackIK(
            scara, fik.PositionYawTask("tool"), fik.ProportionalLaw(), fik.DampedLeastSquares(), compiled=compiled
        ).track(trajectory)
        for compiled in (True, False)
    ]
    converging = np.flatnonzero(np.abs(runs[1].e).max(axis=1) >= 1e-4)[-1] + 1  # |e| < 1e-4 from here on
    first, settled = slice(0, 15), runs[0].t >= runs[1].t[converging]
    assert runs[1].t[converging] <= 1.2
    for compiled_values, generic_values in ((runs[0].q, runs[1].q), (runs[0].e, runs[1].e)):
        np.testing.assert_allclose(compiled_values[first], generic_values[first], rtol=0.0, atol=1e-11)
        np.testing.assert_allclose(compiled_values[settled], generic_values[settled], rtol=0.0, atol=1e-11)
    assert np.abs(runs[0].q[:, 1]).min() < 1e-3  # the elbow did reach its singularity
    # The position IAE agrees to 2 %. The yaw's (3.5e-5 rad s, 0.3 % of the position's) is
    # made in the chaotic window, where two round-off-different runs differ by about 3 %
    # (3.563e-5 and 3.471e-5 rad s measured here with numpy 2.4 and pin 4.1, where the
    # numpy step's eigh and the compiled step's Cholesky round apart from step 1).
    np.testing.assert_allclose(runs[0].iae[:3], runs[1].iae[:3], rtol=2e-2)


@pytest.mark.parametrize("task_kind", ["pose", "position"])
@pytest.mark.parametrize("posture", [None, "auto"], ids=["alone", "with-posture"])
def test_a_joint_held_on_its_limit_stays_in_compiled_code(
    panda: fik.Robot, monkeypatch: pytest.MonkeyPatch, posture: str | None, task_kind: str
) -> None:
    """The Panda (PD+SMC + J^T, a pose or a position task, with and without its null-space
    posture) with its elbow limited to 0.1 rad above home and a target that needs it 0.3 rad
    above: the elbow sits on its limit for most of the run. The one-task stage's compiled run
    holds it there itself (``_compiled._held_resolve``), so that only the step where the joint
    stops and the one after go to numpy, the compiled stack's step is not needed, and the run
    is the numpy run, with its Newton iteration count."""
    pytest.importorskip("numba", reason="the compiled step needs numba (the 'fast' extra)")
    elbow = panda.joint_names.index("panda_joint4")
    upper = float(panda.home[elbow] + 0.1)
    xml = re.sub(
        r'(<joint name="panda_joint4".*?<limit [^>]*upper=")[^"]*(")',
        rf"\g<1>{upper!r}\g<2>",
        panda.urdf_xml,
        flags=re.S,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fik.FeedbackIKWarning)  # meshes are not needed here
        fingers = ["panda_finger_joint1", "panda_finger_joint2"]
        robot = fik.load_urdf(xml, end_effector=panda.end_effector, home=panda.home, locked_joints=fingers)
    q_target = panda.home.copy()
    q_target[elbow] += 0.3
    pose = robot.transform_frame_to_world(q_target)
    if task_kind == "pose":
        task: Task = fik.PoseTask(robot.end_effector)
        target: Trajectory = fik.PoseFunctionTrajectory(lambda _t: pose, duration=0.5, name="beyond-the-limit")
    else:
        task = fik.PositionTask(robot.end_effector)
        target = fik.FunctionTrajectory(lambda _t: pose.translation, duration=0.5, name="beyond-the-limit")
    solvers = [fik.FeedbackIK(robot, task, posture=posture, compiled=c) for c in (True, False)]
    generic = solvers[1].track(target, progress=False)
    numpy_steps = count_numpy_steps(monkeypatch)
    stack_steps: list[int] = []
    stack_step = fik.stepper._CompiledStackStep.step
    monkeypatch.setattr(
        fik.stepper._CompiledStackStep, "step", lambda self, q, k: stack_steps.append(k) or stack_step(self, q, k)
    )
    compiled = solvers[0].track(target, progress=False)
    held = compiled.q[:, elbow] == upper
    assert held.mean() > 0.3 and compiled.q[:, elbow].max() <= upper
    stops = int((held[1:] & ~held[:-1]).sum())
    assert stops >= 1 and len(numpy_steps) <= 2 * stops, (stops, numpy_steps)
    assert len(stack_steps) <= 2 * stops, (stops, stack_steps)
    np.testing.assert_allclose(compiled.q, generic.q, rtol=0.0, atol=1e-11)
    np.testing.assert_allclose(compiled.e, generic.e, rtol=0.0, atol=1e-11)
    assert compiled.solver_iterations == generic.solver_iterations


def test_bench_limits_holds_a_joint_for_about_half_the_run() -> None:
    """``feedback-ik-bench --limits``: the Panda's circle free and with its wrist's upper
    limit at the wrist's median, timed by wall clock around ``track()``; the held run sits on
    the limit for over 30 % of the run and still tracks the circle (the other six joints make
    up for the seventh)."""
    from feedback_ik_bench.tables import bench_limits, format_limits

    figures = bench_limits("panda", duration=10.0, repeats=1)
    held, free = figures["rows"]["joint held"], figures["rows"]["free"]
    assert figures["joint"] == "panda_joint7"
    assert 0.3 <= held["held_share"] <= 0.8 and free["held_share"] == 0.0
    assert held["max_position_error"] < 1e-5 and free["max_position_error"] < 1e-5
    assert figures["ratio"] == held["wall_us_per_step"] / free["wall_us_per_step"] > 0.0
    assert "held / free" in format_limits(figures)


@pytest.mark.parametrize("sampled", [False, True], ids=["circle", "sampled-poses"])
def test_a_run_ends_on_its_trajectorys_end_when_dt_does_not_divide_it(ur5: fik.Robot, sampled: bool) -> None:
    """A 1.0005 s path at dt = 1 ms stopped at 1.0 s, 31.6 um short of its end pose, with
    nothing said. The run now ends at t = 1.0005 s on the end pose, at the loop's accuracy."""
    start = ur5.transform_frame_to_world(ur5.home)
    path: PoseTrajectory = fik.CirclePoseTrajectory(start, duration=1.0005)
    if sampled:
        times = np.linspace(0.0, 1.0005, 11)
        path = fik.SampledPoseTrajectory(times, path.poses(times))
    result = fik.FeedbackIK(ur5, fik.PoseTask(ur5.end_effector), dt=1e-3).track(path, progress=False)
    assert result.t[-1] == 1.0005 and result.t.size == 1002
    end = path.poses(np.array([1.0005]))[0]
    reached = ur5.transform_frame_to_world(result.q[-1])
    assert np.linalg.norm(reached.translation - end.translation) < 1e-6


def test_the_default_posture_holds_the_runs_start_not_the_home(panda: fik.Robot) -> None:
    """The posture pulled toward ``robot.home`` even when a run started from ``q0``: 0.8 rad
    away from home, its error began at 0.8 rad and the arm swung toward the home. It now holds
    the start (compiled and numpy alike, to 1e-11), in ``track`` and in the controller."""
    q0 = panda.home.copy()
    q0[0] += 0.8
    q0[2] -= 0.5
    path = fik.CirclePoseTrajectory(panda.transform_frame_to_world(q0), duration=2.0)
    runs = [
        fik.FeedbackIK(panda, fik.PoseTask("panda_hand_tcp"), compiled=compiled).track(path, q0=q0, progress=False)
        for compiled in (True, False)
    ]
    np.testing.assert_allclose(runs[0].q, runs[1].q, atol=1e-11)
    posture = runs[0].task_errors["posture"]
    assert np.abs(posture[0]).max() < 1e-12  # at the start, the posture is met
    assert np.abs(posture).max() < 0.3  # toward the home it would start at 0.8 rad
    controller = fik.FeedbackController(fik.FeedbackIK(panda, fik.PoseTask("panda_hand_tcp")), q0=q0)
    controller.step(path.poses(np.array([1e-3]))[0])
    assert np.abs(controller.errors["posture"]).max() < 1e-3


def test_a_task_missed_while_a_joint_is_held_names_the_joint_and_its_share(ur5: fik.Robot) -> None:
    """An arm whose elbow sat on its limit for much of a run missed its circle, and the only
    word was "passes close to singular" (the check counted the held joint as free), or nothing.
    Both warnings now name the held joint; the miss gives its share of the run."""
    import xml.etree.ElementTree as ET

    root = ET.fromstring(ur5.urdf_xml)
    elbow = ur5.home[ur5.joint_names.index("elbow_joint")]
    for joint in root.iter("joint"):
        if joint.get("name") == "elbow_joint" and joint.find("limit") is not None:
            joint.find("limit").set("lower", str(elbow - 0.02))
            joint.find("limit").set("upper", str(elbow + 0.02))
    narrow = fik.load_urdf(ET.tostring(root, encoding="unicode"), end_effector=ur5.end_effector, home=ur5.home)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fik.FeedbackIK(narrow, fik.PoseTask("tool0")).track(fik.se3_test_path(ur5, duration=5.0), progress=False)
    messages = [str(warning.message) for warning in caught]
    assert any(re.match(r"task 'pose:tool0' missed by up to .* elbow_joint \(\d+% of the run\)", m) for m in messages)
    assert any("singular configuration of 'tool0'" in m and "with elbow_joint held on its limit" in m for m in messages)
    with warnings.catch_warnings():
        warnings.simplefilter("error", fik.FeedbackIKWarning)  # the same circle within the limits: no word
        fik.FeedbackIK(ur5, fik.PoseTask("tool0")).track(fik.se3_test_path(ur5, duration=5.0), progress=False)
