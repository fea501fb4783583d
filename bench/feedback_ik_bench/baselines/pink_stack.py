"""pink on a whole stack of tasks, as the peer of a feedback-ik stack in ``feedback-ik-bench``.

pink sums its tasks' costs in one QP per step, with no strict priorities; a feedback-ik
stack's priorities become costs 1000 times apart: cost 1000 for priority 0, 1 for priority 1,
1e-3 for priority 2 and so on (the posture, at the lowest priority, gets 1e-3 at most). Each
task maps to its pink twin: a pose task to a ``FrameTask`` (position and orientation cost
equal), a position task to a ``FrameTask`` with orientation cost 0, the centre of mass to a
``ComTask`` and a joint task to a ``PostureTask``. At each step every moving target is set
to its value at the end of the step and ``solve_ik`` (daqp, with the model's configuration
limits) gives the velocity, which ``integrate_inplace`` applies.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from feedback_ik.exceptions import FeedbackIKError
from feedback_ik.robot import Robot
from feedback_ik.tasks import CenterOfMassTask, JointTask, PoseTask, PositionTask, Task

FloatArray = NDArray[np.float64]


def pink_cost(priority: int, lowest: int) -> float:
    """The pink cost of a task at ``priority`` (0 the highest) in a stack whose lowest level is
    ``lowest``: 1000 at priority 0, each level 1000 times below the one above, and at most 1e-3
    for the lowest (the posture) of a stack of more than one level."""
    cost = 10.0 ** (3 * (1 - priority))
    return min(cost, 1e-3) if priority == lowest and lowest > 0 else cost


def run_pink_stack(
    robot: Robot,
    tasks: Sequence[Task],
    targets: Sequence[Sequence[Any]],
    dt: float,
    q0: FloatArray | None = None,
) -> tuple[FloatArray, float]:
    """Run pink on the stack's tasks along sampled targets (one sequence per task, as
    :meth:`feedback_ik.stepper.Stepper.sample` gives them).

    Returns:
        ``(q, seconds)``: the configurations at every sample and the wall time of the whole
        call, pink's set-up included.

    Raises:
        FeedbackIKError: if pink or daqp is not installed, or a task has no pink twin.
    """
    start = time.perf_counter()
    try:
        import pink
        from pink.tasks import ComTask, FrameTask, PostureTask
    except ImportError as error:
        raise FeedbackIKError("the pink baseline needs the 'pink' extra: pip install -e './bench[pink]'") from error
    lowest = max(task.priority for task in tasks)
    peers: list[Any] = []
    for task in tasks:
        cost = pink_cost(task.priority, lowest) * task.weight
        if isinstance(task, PoseTask):
            peers.append(FrameTask(task.frame, position_cost=cost, orientation_cost=cost))
        elif isinstance(task, PositionTask):
            peers.append(FrameTask(task.frame, position_cost=cost, orientation_cost=0.0))
        elif isinstance(task, CenterOfMassTask):
            peers.append(ComTask(cost=cost))
        elif isinstance(task, JointTask):
            peers.append(PostureTask(cost=cost))
        else:
            raise FeedbackIKError(f"pink has no twin of a {task.kind} task")
    q = np.array(robot.home if q0 is None else q0, dtype=float)
    data = robot.model.createData()
    configuration = pink.Configuration(robot.model, data, q)
    count = len(targets[0])
    log = np.empty((count, robot.nq))

    def set_targets(k: int) -> None:
        for task, peer, sampled in zip(tasks, peers, targets, strict=True):
            target = sampled[k]
            if isinstance(task, PositionTask):
                pose = pin.SE3(np.eye(3), np.asarray(target, dtype=float))
                peer.set_target(pose)
            else:
                peer.set_target(target)

    for k in range(count - 1):
        log[k] = configuration.q
        set_targets(k + 1)
        velocity = pink.solve_ik(configuration, peers, dt, solver="daqp")
        configuration.integrate_inplace(velocity, dt)
    log[-1] = configuration.q
    return log, time.perf_counter() - start
