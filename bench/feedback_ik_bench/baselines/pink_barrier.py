"""pink's SelfCollisionBarrier as a peer of the collision constraint (optional extra ``pink``).

pink keeps pairs apart with a control barrier function in its QP: a soft-ish barrier whose
gain trades the approach speed against the tasks, with no hard floor on the distance. It runs
here on the very bodies and pairs of our :class:`~feedback_ik.collision.CollisionModel` (its
convex hulls and chosen pairs), with position tasks on frames whose targets come from
trajectories, at the same ``dt``, solved by daqp.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from feedback_ik.collision import CollisionModel
from feedback_ik.exceptions import FeedbackIKError
from feedback_ik.robot import Robot
from feedback_ik.trajectories import Trajectory


def run_pink_self_collision(
    robot: Robot,
    frames: Sequence[str],
    trajectories: Sequence[Trajectory],
    model: CollisionModel,
    dt: float = 1e-3,
    d_min: float = 0.02,
    gain: float = 1.0,
) -> tuple[np.ndarray, float]:
    """Track each frame's position trajectory with pink, its ``SelfCollisionBarrier`` on every
    pair of ``model`` (``d_min`` [m], ``gain``, pink's ``safe_displacement_gain`` 1).

    Returns:
        The configurations at every step, ``(N, nq)``, and the loop's wall time [s].

    Raises:
        FeedbackIKError: if pink or daqp is not installed.
    """
    try:
        import pink
        from pink.barriers import SelfCollisionBarrier
        from pink.tasks import FrameTask
    except ImportError as error:
        raise FeedbackIKError("the pink peer needs the 'pink' extra: pip install -e './bench[pink]'") from error
    geometry = model.geometry
    configuration = pink.Configuration(
        robot.model,
        robot.model.createData(),
        robot.home.copy(),
        collision_model=geometry,
        collision_data=pin.GeometryData(geometry),
    )
    tasks = [FrameTask(frame, position_cost=1.0, orientation_cost=0.0) for frame in frames]
    barrier = SelfCollisionBarrier(n_collision_pairs=len(geometry.collisionPairs), gain=gain, d_min=d_min)
    t = trajectories[0].sample_times(dt)
    targets = [trajectory.positions(t) for trajectory in trajectories]
    frame_ids = [robot.frame_id(frame) for frame in frames]
    log = np.empty((t.size, robot.nq))
    start = time.perf_counter()
    for k in range(t.size - 1):
        log[k] = configuration.q
        for task, frame_id, path in zip(tasks, frame_ids, targets, strict=True):
            pose = configuration.data.oMf[frame_id].copy()
            pose.translation = path[k + 1]
            task.set_target(pose)
        velocity = pink.solve_ik(configuration, tasks, dt, solver="daqp", barriers=[barrier])
        configuration.integrate_inplace(velocity, dt)
    log[-1] = configuration.q
    return log, time.perf_counter() - start
