"""Analytic inverse kinematics of 6R arms, every branch at once (the ``analytic`` extra).

A chain of six revolute joints whose axes meet or are parallel in the patterns of Pieper's
and the Stanford, UR or spherical-wrist families has closed-form solutions: up to 16
configurations for a pose, found by subproblems of Paden and Kahan. EAIK (Ostermeier et al.,
2024) finds the decomposition from the joint axes and solves it. :class:`AnalyticIK` hands
EAIK the chain in its product-of-exponentials form,

    T(q) = exp([S_1] q_1) ... exp([S_6] q_6) T(0),                                      (A1)

with each joint's axis ``h_i`` and a point ``p_i`` on it taken from Pinocchio at the zero
configuration, so that ``P = (p_1, p_2 - p_1, ..., p_tool - p_6)`` and EAIK's tool frame
has the world's orientation at zero: ours is EAIK's times ``(R_tool(0), 0)``.

EAIK knows no joint limits, and an angle and the same angle plus a turn reach the same pose.
Each branch's angles are therefore moved by whole turns to the value nearest the seed, and by
one more turn into the limits if they lie beyond them; a branch that still does not fit is
dropped. Every branch kept, EAIK's least-squares ones included, is checked by our own
forward kinematics: ``|log6(T(q)^-1 T_d)|`` within the tolerance. The check and the
wrapping run in compiled code (:func:`feedback_ik._compiled_run.analytic_branches`, one call
for a whole batch) beside the numpy reference here.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from . import _compiled, _compiled_kinematics, _compiled_run
from .checks import check_flag, check_integer, check_pose_array, check_real
from .exceptions import InvalidParameterError, SolverError
from .limits import nominal_configuration
from .poses import target_pose
from .robot import Robot

FloatArray = NDArray[np.float64]

#: Pinocchio's revolute joints: the ones with one angle (any axis), and the continuous ones.
_ANGLE_JOINTS = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")
_CONTINUOUS_JOINTS = ("JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned")
_TURN = 2.0 * math.pi
#: :meth:`AnalyticIK.solutions_many` checks fewer targets than this on one thread.
_TARGETS_PER_THREAD = 256


class AnalyticIK:
    """Every analytic solution of a 6R arm's frame pose, by EAIK (module docstring).

    Args:
        robot: The robot.
        frame: The frame to place; the robot's end effector by default.

    Attributes:
        family: EAIK's name for the arm's decomposition (``"Spherical wrist"``, ...).

    Raises:
        SolverError: if EAIK is not installed (the ``analytic`` extra), the frame's chain is
            not six revolute joints, or EAIK knows no decomposition for its axes.
    """

    def __init__(self, robot: Robot, frame: str | None = None) -> None:
        if not isinstance(robot, Robot):
            raise InvalidParameterError(f"AnalyticIK needs a feedback_ik Robot, got {type(robot).__name__}")
        try:
            from eaik.IK_HP import HPRobot
        except ImportError as error:
            raise SolverError(
                "analytic IK needs EAIK: pip install 'feedback-ik[analytic]' (or pip install eaik)"
            ) from error
        model = robot.model
        frame = robot.end_effector if frame is None else frame
        frame_id = robot.frame_id(frame)
        chain = list(model.supports[model.frames[frame_id].parentJoint])[1:]
        kinds = [model.joints[index].shortname() for index in chain]
        if len(chain) != 6 or any(kind not in _ANGLE_JOINTS + _CONTINUOUS_JOINTS for kind in kinds):
            listed = ", ".join(
                f"{model.names[i]} ({kind.removeprefix('JointModel')})" for i, kind in zip(chain, kinds, strict=True)
            )
            raise SolverError(
                f"analytic IK solves chains of 6 revolute joints; the chain to {frame!r} has {len(chain)}: {listed}"
            )
        data = model.createData()
        pin.framesForwardKinematics(model, data, pin.neutral(model))
        axes, points = [], []
        for index in chain:
            joint = model.joints[index]
            local = _compiled_kinematics.joint_axis(joint)
            axes.append(data.oMi[index].rotation @ local)
            points.append(np.array(data.oMi[index].translation))
        tool = data.oMf[frame_id]
        offsets = np.diff(np.vstack([np.zeros(3), *points, tool.translation]), axis=0)
        solver = HPRobot(np.array(axes), offsets)
        if not solver.hasKnownDecomposition():
            raise SolverError(
                f"EAIK knows no analytic decomposition for the chain to {frame!r} ({solver.getKinematicFamily()})"
            )
        self.robot, self.frame = robot, frame
        self.family = str(solver.getKinematicFamily())
        self._solver = solver
        # T = T_eaik (R_tool(0), 0), so EAIK's target is T_d (R_tool(0), 0)^-1.
        self._tool_inverse = np.eye(4)
        self._tool_inverse[:3, :3] = np.array(tool.rotation).T
        self._idx_q = np.array([model.joints[index].idx_q for index in chain], dtype=np.int64)
        self._continuous = np.array([kind in _CONTINUOUS_JOINTS for kind in kinds])
        #: Whether ``q`` is a plain vector (no joint of the model has a (cos, sin) pair or more).
        self.plain = _compiled_kinematics.plain_vector(model)
        lower, upper = robot.lower_limits, robot.upper_limits
        self._lower = np.where(self._continuous, -np.inf, lower[self._idx_q])
        self._upper = np.where(self._continuous, np.inf, upper[self._idx_q])
        self._chain = _compiled_kinematics.KinematicChain.build(model, frame_id)
        self._nv = model.nv

    def __repr__(self) -> str:
        return f"AnalyticIK(robot={self.robot.name!r}, frame={self.frame!r}, family={self.family!r})"

    def branches(self, target: pin.SE3) -> tuple[FloatArray, NDArray[np.bool_]]:
        """EAIK's own answer: every branch's six angles ``(k, 6)`` [rad], in the chain's order,
        and whether each is a least-squares one (not exact)."""
        solution = self._solver.IK(target.homogeneous @ self._tool_inverse)
        return np.asarray(solution.Q, dtype=float).reshape(-1, 6), np.asarray(solution.is_LS, dtype=bool)

    def solutions(
        self, target: pin.SE3, q0: FloatArray | None = None, tolerance: float = 1e-5, compiled: bool = True
    ) -> FloatArray:
        """The distinct branches that fit the joint limits and reach ``target`` within
        ``tolerance`` by our forward kinematics, as configurations ``(k, nq)``. EAIK's
        least-squares branches are checked like the others: at a singular pose (the UR5's
        zero configuration, say) EAIK flags every branch least-squares, and some are exact.

        Args:
            target: The frame's pose in the world.
            q0: The seed: each angle is moved by whole turns to the value nearest it, and the
                joints off the chain keep its values; the middle of the limits by default.
            tolerance: The largest ``|log6(T(q)^-1 T_d)|`` kept.
            compiled: Whether to wrap and check the branches in compiled code (numba), when
                installed; the same rows either way.
        """
        robot = self.robot
        pose = target_pose(target)
        tolerance = check_real(tolerance, "AnalyticIK tolerance", positive=True)
        compiled = check_flag(compiled, "AnalyticIK compiled")
        q0 = nominal_configuration(robot) if q0 is None else robot.check_configuration(q0, what="seed q0")
        return self.checked_solutions(pose, q0, tolerance, compiled)[0]

    def checked_solutions(
        self, target: pin.SE3, q0: FloatArray, tolerance: float, compiled: bool = True
    ) -> tuple[FloatArray, FloatArray]:
        """:meth:`solutions` for a checked seed, with each row's ``|log6(T(q)^-1 T_d)|``."""
        angles = self.branches(target)[0]
        if compiled and _compiled.AVAILABLE and self._chain is not None:
            out, errors, _, counts = self._check_all([angles], target.homogeneous[None], q0, tolerance, 1)
            kept = int(counts[0])
            return out[:kept], errors[:kept]
        return self._solutions_numpy(angles, q0, target, tolerance)

    def solutions_many(
        self,
        targets: Sequence[pin.SE3] | FloatArray,
        q0: FloatArray | None = None,
        tolerance: float = 1e-5,
        compiled: bool = True,
        threads: int | None = None,
    ) -> list[FloatArray]:
        """:meth:`solutions` for many targets in one call: EAIK solves the batch on ``threads``
        threads, and the branches of every target are wrapped and checked in one compiled call.

        Args:
            targets: The frame's poses in the world: ``pinocchio.SE3`` objects or an
                ``(N, 4, 4)`` array of homogeneous matrices.
            q0: The seed of every target (see :meth:`solutions`).
            tolerance: The largest ``|log6(T(q)^-1 T_d)|`` kept.
            compiled: Whether to wrap and check in compiled code (numba), when installed.
            threads: EAIK's worker threads; every core by default.

        Returns:
            One ``(k_n, nq)`` array per target, in the order given: row for row what
            :meth:`solutions` returns for it.
        """
        robot = self.robot
        matrices = check_pose_array(targets, "AnalyticIK targets")
        tolerance = check_real(tolerance, "AnalyticIK tolerance", positive=True)
        compiled = check_flag(compiled, "AnalyticIK compiled")
        threads = (os.cpu_count() or 1) if threads is None else check_integer(threads, "AnalyticIK threads", minimum=1)
        q0 = nominal_configuration(robot) if q0 is None else robot.check_configuration(q0, what="seed q0")
        if not matrices.shape[0]:
            return []
        answers = self._solver.IK_batched(list(matrices @ self._tool_inverse), threads)
        found = [answer.Q for answer in answers]  # (k, 6) arrays
        if not (compiled and _compiled.AVAILABLE and self._chain is not None):
            return [
                self._solutions_numpy(np.reshape(angles, (-1, 6)), q0, pin.SE3(matrix), tolerance)[0]
                for angles, matrix in zip(found, matrices, strict=True)
            ]
        out, _, offsets, counts = self._check_all(found, matrices, q0, tolerance, threads)
        return [out[start : start + count] for start, count in zip(offsets[:-1].tolist(), counts.tolist(), strict=True)]

    def _check_all(
        self, found: list[FloatArray], matrices: FloatArray, q0: FloatArray, tolerance: float, threads: int
    ) -> tuple[FloatArray, FloatArray, NDArray[np.int64], NDArray[np.int64]]:
        """Every target's branches ``found[n]`` ``(k_n, 6)`` wrapped and checked against
        ``matrices[n]`` by :func:`feedback_ik._compiled_run.analytic_branches`, on up to
        ``threads`` threads, each with scratch of its own: ``(out, errors, offsets, counts)``,
        target ``n``'s ``counts[n]`` rows kept from row ``offsets[n]`` of ``out`` and ``errors``."""
        offsets = np.zeros(len(found) + 1, dtype=np.int64)
        np.cumsum([len(angles) for angles in found], out=offsets[1:])
        branches = np.concatenate([angles for angles in found if len(angles)] or [np.zeros((0, 6))], dtype=float)
        out, errors = np.empty((branches.shape[0], q0.size)), np.empty(branches.shape[0])
        counts = np.empty(len(found), dtype=np.int64)

        def check(first: int, last: int) -> None:
            _compiled_run.analytic_branches(
                branches, offsets, first, last, self._lower, self._upper, self._idx_q, self._continuous, q0,
                self._chain.joints, self._chain.values, matrices, tolerance * tolerance,
                _compiled_run.work_table(), np.zeros((6, self._nv)), out, errors, counts,
            )  # fmt: skip

        parts = max(1, min(threads, math.ceil(len(found) / _TARGETS_PER_THREAD)))
        bounds = [len(found) * part // parts for part in range(parts + 1)]
        if parts > 1:
            with ThreadPoolExecutor(parts) as pool:
                list(pool.map(check, bounds[:-1], bounds[1:]))
        else:
            check(0, len(found))
        return out, errors, offsets, counts

    def _solutions_numpy(
        self, branches: FloatArray, q0: FloatArray, target: pin.SE3, tolerance: float
    ) -> tuple[FloatArray, FloatArray]:
        """The numpy reference of :func:`feedback_ik._compiled_run.analytic_branches`."""
        robot, rows, errors = self.robot, [], []
        reference = _seed_angles(q0, self._idx_q, self._continuous)
        for branch in branches:
            wrapped = reference + np.remainder(branch - reference + math.pi, _TURN) - math.pi
            wrapped = np.where(wrapped > self._upper, wrapped - _TURN, wrapped)
            wrapped = np.where(wrapped < self._lower, wrapped + _TURN, wrapped)
            if not ((wrapped >= self._lower) & (wrapped <= self._upper)).all():
                continue
            q = q0.copy()
            for angle, index, continuous in zip(wrapped, self._idx_q, self._continuous, strict=True):
                if continuous:
                    q[index], q[index + 1] = math.cos(angle), math.sin(angle)
                else:
                    q[index] = angle
            error = float(np.linalg.norm(pin.log6(robot.transform_frame_to_world(q, self.frame).actInv(target)).vector))
            if error <= tolerance and all(np.abs(q - other).max() > _compiled_run.DISTINCT for other in rows):
                rows.append(q)
                errors.append(error)
        return np.array(rows).reshape(-1, q0.size), np.array(errors)


def _seed_angles(q0: FloatArray, idx_q: NDArray[np.int64], continuous: NDArray[np.bool_]) -> FloatArray:
    """The chain's angles at ``q0`` [rad] (a continuous joint's from its cos and sin)."""
    return np.array(
        [
            math.atan2(q0[index + 1], q0[index]) if unbounded else q0[index]
            for index, unbounded in zip(idx_q.tolist(), continuous.tolist(), strict=True)
        ]
    )
