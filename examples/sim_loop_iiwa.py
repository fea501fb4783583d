"""The online controller driving a simulated KUKA iiwa in PyBullet, at 1 kHz.

Each control period, :class:`feedback_ik.FeedbackController` takes one step toward a 5 cm SE3
circle and streams the joint positions it gives to PyBullet's joint position controllers, with
the URDF's torque limits; PyBullet integrates the arm's own dynamics under gravity. The
end-effector error is measured in PyBullet's kinematics (``getLinkState``), not ours.

Run ``python examples/sim_loop_iiwa.py`` (5 s); ``--duration`` changes it. Needs the ``sim``
extra (``pip install -e '.[sim]'``).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pybullet
import pybullet_data

import feedback_ik as fik

DT = 1e-3  # [s], the control period and PyBullet's time step
FRAME = "lbr_iiwa_link_7"


def main(duration: float = 5.0) -> dict[str, float]:
    urdf = Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf"
    robot = fik.load_urdf(urdf, end_effector=FRAME)  # a well-conditioned default home
    controller = fik.FeedbackController(fik.FeedbackIK(robot, fik.PoseTask(FRAME), dt=DT))
    circle = fik.CirclePoseTrajectory(robot.transform_frame_to_world(robot.home), radius=0.05, duration=duration)

    client = pybullet.connect(pybullet.DIRECT)
    try:
        pybullet.setGravity(0.0, 0.0, -9.81, physicsClientId=client)
        pybullet.setTimeStep(DT, physicsClientId=client)
        arm = pybullet.loadURDF(str(urdf), useFixedBase=True, physicsClientId=client)
        joints = {
            pybullet.getJointInfo(arm, i, physicsClientId=client)[1].decode(): i
            for i in range(pybullet.getNumJoints(arm, physicsClientId=client))
        }
        order = [joints[name] for name in robot.joint_names]  # Pinocchio's joint order, PyBullet's indices
        efforts = [pybullet.getJointInfo(arm, i, physicsClientId=client)[10] for i in order]
        links = {pybullet.getJointInfo(arm, i, physicsClientId=client)[12].decode(): i for i in joints.values()}
        tool = links[FRAME]  # PyBullet indexes a link by the joint above it
        for index, value in zip(order, robot.home, strict=True):
            pybullet.resetJointState(arm, index, float(value), physicsClientId=client)

        times = circle.sample_times(DT)
        poses = circle.poses(times)
        errors = np.empty(times.size - 1)
        start = time.perf_counter()
        for k in range(times.size - 1):
            q_target = controller.step(poses[k], poses[k + 1])
            pybullet.setJointMotorControlArray(
                arm,
                order,
                pybullet.POSITION_CONTROL,
                targetPositions=q_target.tolist(),
                forces=efforts,
                physicsClientId=client,
            )
            pybullet.stepSimulation(physicsClientId=client)
            position = pybullet.getLinkState(arm, tool, computeForwardKinematics=True, physicsClientId=client)[4]
            errors[k] = np.linalg.norm(np.array(position) - poses[k + 1].translation)
        seconds = time.perf_counter() - start
    finally:
        pybullet.disconnect(client)

    settled = times[1:] >= 0.5
    figures = {
        "max_error_after_0.5s_m": float(errors[settled].max()) if settled.any() else float("nan"),
        "rms_error_m": float(np.sqrt(np.mean(errors**2))),
        "steps_per_second": (times.size - 1) / seconds,
    }
    for name, value in figures.items():
        print(f"{name:>24}: {value:.3g}")
    return figures


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="seconds of motion; default: 5")
    main(parser.parse_args().duration)
