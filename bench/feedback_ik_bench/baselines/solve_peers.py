"""Other IK libraries' pose solvers on the targets of feedback-ik's solve benchmark.

Each peer wraps one library's public per-target call behind :meth:`Peer.solve`, which takes a
target pose and a seed in feedback-ik's configuration and returns an answer in feedback-ik's
configuration (or ``None`` when the library reports failure). What a user does once per robot
(parsing the URDF, building the solver) is done when the peer is made, and its wall time is
:attr:`Peer.setup_s`. :func:`run_peer` times every :meth:`Peer.solve` call by the wall clock
and checks every answer with feedback-ik's own forward kinematics: an answer succeeds when
``|log6(T(q)^-1 T*)| <= 1e-5``, whatever the library claimed.

The peers:

* ``"trac-ik"``: TRAC-IK (KDL Newton and SQP, run concurrently) through ``pytracik``.
* ``"rtb-lm"``: the Robotics Toolbox for Python's C++ Levenberg-Marquardt, ``ETS.ik_LM``.
* ``"eaik"``: EAIK's analytic IK of 6R arms, every branch at once.
* ``"ikpy"``: ikpy's SciPy least-squares IK (slow: give it a subsample of the targets).

Every peer solves for the robot's end-effector frame (a fixed-joint child link such as the
UR5's ``tool0`` included), from the URDF's root link, and maps its joint order to feedback-ik's
by joint names (continuous joints, stored by Pinocchio as cos and sin, by their angle). The
mapping is checked when a peer is made, by the peer's own forward kinematics against ours.

Run it as ``python -m feedback_ik_bench.baselines.solve_peers ur5 panda`` (``iiwa`` is pybullet's
KUKA iiwa): one JSON line per robot and peer.
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import json
import math
import os
import re
import statistics
import sys
import tempfile
import time
import warnings
import xml.etree.ElementTree as ElementTree
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

TOLERANCE = 1e-5
"""Success threshold of feedback-ik's check: the norm of ``log6`` of the pose error."""

_TURN = 2 * math.pi
_FK_CHECK = 1e-9  # how closely a peer's forward kinematics must match ours when it is made
_LIMIT_SLACK = 1e-9  # [rad or m] beyond feedback-ik's joint limits, an answer counts as outside them


def _version(distribution: str) -> str:
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:  # pragma: no cover - installed without metadata
        return "?"


@dataclass(frozen=True)
class _Joint:
    name: str
    kind: str
    child: str


def _chain(urdf_xml: str, tip: str) -> tuple[str, list[_Joint]]:
    """The URDF's root link and the joints (fixed ones included) from it to the link ``tip``."""
    root = ElementTree.fromstring(urdf_xml)
    by_child: dict[str, tuple[_Joint, str]] = {}
    for element in root.findall("joint"):  # direct children only: not <transmission>'s <joint>
        parent, child = element.find("parent"), element.find("child")
        if parent is None or child is None:
            continue
        joint = _Joint(element.get("name", ""), element.get("type", "fixed"), child.get("link", ""))
        by_child[joint.child] = (joint, parent.get("link", ""))
    links = {element.get("name") for element in root.findall("link")}
    if tip not in links:
        raise ValueError(f"the end effector {tip!r} is not a link of the URDF (a frame added by feedback-ik?)")
    joints, link = [], tip
    while link in by_child:
        joint, link = by_child[link]
        joints.append(joint)
    return link, joints[::-1]


def _actuated(joints: Sequence[_Joint]) -> list[str]:
    return [joint.name for joint in joints if joint.kind != "fixed"]


@contextlib.contextmanager
def _mesh_free_urdf(robot: Any) -> Iterator[Path]:
    """The robot's URDF with its visual and collision elements stripped, in a temporary file.

    IK needs no meshes, and without them no ``package://`` path is left to resolve. The file
    is removed when the context ends.
    """
    xml = re.sub(r"<(collision|visual)>.*?</\1>", "", robot.urdf_xml, flags=re.S)
    with tempfile.TemporaryDirectory(prefix="feedback-ik-peer-") as folder:
        path = Path(folder) / "robot.urdf"
        path.write_text(xml)
        yield path


class JointMap:
    """Between a peer's joint vector (its order, one angle per joint) and feedback-ik's ``q``.

    Args:
        robot: The feedback-ik robot.
        names: The peer's joint names, in the peer's order.

    Raises:
        ValueError: If a name is not a joint of feedback-ik's model (a locked joint, say), a
            joint is neither one-dimensional nor a continuous (cos, sin) joint, or some of the
            model's joints are not among ``names``.
    """

    def __init__(self, robot: Any, names: Sequence[str]) -> None:
        model = robot.model
        self.names = list(names)
        self._neutral = np.array(pin.neutral(model))
        single, circle = [], []
        lower, upper = [], []
        for k, name in enumerate(self.names):
            if not model.existJointName(name):
                raise ValueError(f"joint {name!r} is not in feedback-ik's model (locked?): the peer would move it")
            joint = model.joints[model.getJointId(name)]
            if joint.nq == 1 and joint.nv == 1:
                single.append((k, joint.idx_q))
                lower.append(model.lowerPositionLimit[joint.idx_q])
                upper.append(model.upperPositionLimit[joint.idx_q])
            elif joint.nq == 2 and joint.nv == 1:
                circle.append((k, joint.idx_q))
                lower.append(-np.inf)
                upper.append(np.inf)
            else:
                raise ValueError(f"joint {name!r} ({joint.shortname()}) is not a 1-DOF joint")
        if model.nv != len(self.names):
            raise ValueError(f"the peer's chain has {len(self.names)} joints, feedback-ik's model {model.nv}")
        single_, circle_ = np.array(single, dtype=int).reshape(-1, 2), np.array(circle, dtype=int).reshape(-1, 2)
        self._single_peer, self._single_q = single_[:, 0].copy(), single_[:, 1].copy()
        self._circle_peer, self._circle_cos = circle_[:, 0].copy(), circle_[:, 1].copy()
        self._circle_sin = self._circle_cos + 1
        self._has_circle = len(circle) > 0
        self.lower = np.array(lower)
        """Lower limits in the peer's order (``-inf`` for continuous joints)."""
        self.upper = np.array(upper)
        """Upper limits in the peer's order (``inf`` for continuous joints)."""
        self.continuous = ~np.isfinite(self.lower)
        """Which of the peer's joints are continuous."""

    def from_ours(self, q: FloatArray) -> FloatArray:
        """feedback-ik's configuration as the peer's joint vector."""
        q = np.asarray(q, dtype=float)
        values = np.empty(len(self.names))
        values[self._single_peer] = q[self._single_q]
        if self._has_circle:
            values[self._circle_peer] = np.arctan2(q[self._circle_sin], q[self._circle_cos])
        return values

    def to_ours(self, values: Sequence[float] | FloatArray) -> FloatArray:
        """The peer's joint vector as feedback-ik's configuration."""
        values = np.asarray(values, dtype=float)
        q = self._neutral.copy()
        q[self._single_q] = values[self._single_peer]
        if self._has_circle:
            angles = values[self._circle_peer]
            q[self._circle_cos] = np.cos(angles)
            q[self._circle_sin] = np.sin(angles)
        return q


def _check_fk(robot: Any, joints: JointMap, fk: Callable[[FloatArray], FloatArray], peer: str) -> None:
    """Raise ValueError unless the peer's forward kinematics (peer order) match ours."""
    rng = np.random.default_rng(12345)
    for _ in range(5):
        q = robot.random_configuration(rng)
        theirs = np.asarray(fk(joints.from_ours(q)), dtype=float)
        ours = robot.transform_frame_to_world(q).homogeneous
        if not np.allclose(theirs, ours, atol=_FK_CHECK, rtol=0.0):
            raise ValueError(
                f"{peer}'s forward kinematics differ from feedback-ik's by {np.abs(theirs - ours).max():.3g}"
            )


class Peer:
    """One library's pose IK for one robot, built once.

    Attributes:
        name: The peer's name in :data:`PEERS`.
        settings: One line on the settings used (tolerance, iterations, restarts, limits).
        setup_s: Wall time of the once-per-robot set-up [s].
        reports_failure: Whether the library says when it failed (ikpy does not).
    """

    name: str = ""
    settings: str = ""
    setup_s: float = 0.0
    reports_failure: bool = True

    def solve(self, target: pin.SE3, seed: FloatArray) -> FloatArray | None:
        """Solve for ``target`` (the end effector in the world) from ``seed``.

        Args:
            target: The desired pose of ``robot.end_effector`` in the world frame.
            seed: The initial guess, in feedback-ik's configuration.

        Returns:
            The answer in feedback-ik's configuration, or ``None`` if the library reported
            failure.
        """
        raise NotImplementedError

    def reset_statistics(self) -> None:
        """Forget what :meth:`statistics` would report (called by :func:`run_peer`)."""

    def statistics(self) -> dict[str, Any]:
        """Peer-specific figures gathered since :meth:`reset_statistics`."""
        return {}


class TracIKPeer(Peer):
    """TRAC-IK through ``pytracik``'s compiled module.

    The seed is the given one; TRAC-IK restarts from random seeds itself until the timeout.
    Its URDF limits are read as float32 (and the Panda's ``<safety_controller>`` elements come
    back as limits near zero), so the limits are set explicitly from feedback-ik's model;
    continuous joints keep TRAC-IK's own +-FLT_MAX, by which it knows them as continuous.
    The call timed is ``pytracik.ik`` (the quaternion taken from Pinocchio inside
    :meth:`solve`); ``trac_ik.TracIK.ik`` is a Python wrapper around the same call.

    Args:
        robot: The feedback-ik robot.
        timeout: TRAC-IK's time budget per call [s].
        solve_type: ``"Speed"``, ``"Distance"``, ``"Manip1"`` or ``"Manip2"``.
    """

    name = "trac-ik"

    def __init__(self, robot: Any, timeout: float = 5e-3, solve_type: str = "Speed") -> None:
        try:
            import pytracik
        except ImportError as error:
            raise ImportError("the trac-ik peer needs pytracik: pip install pytracik") from error
        root, chain = _chain(robot.urdf_xml, robot.end_effector)
        names = _actuated(chain)
        self.joints = JointMap(robot, names)
        eps = TOLERANCE / np.sqrt(6.0)
        start = time.perf_counter()
        solver = pytracik.TRAC_IK(
            root, robot.end_effector, robot.urdf_xml, timeout, eps, getattr(pytracik.SolveType, solve_type)
        )
        if pytracik.get_num_joints(solver) != len(names):
            raise ValueError(f"TRAC-IK found {pytracik.get_num_joints(solver)} joints, the URDF chain {len(names)}")
        read_lower = np.array(pytracik.get_joint_lower_bounds(solver))
        read_upper = np.array(pytracik.get_joint_upper_bounds(solver))
        lower = np.where(self.joints.continuous, read_lower, self.joints.lower)
        upper = np.where(self.joints.continuous, read_upper, self.joints.upper)
        pytracik.set_joint_limits(solver, lower.tolist(), upper.tolist())
        self.setup_s = time.perf_counter() - start
        self._solver, self._ik = solver, pytracik.ik
        got = np.array(pytracik.get_joint_lower_bounds(solver)), np.array(pytracik.get_joint_upper_bounds(solver))
        if not (np.allclose(got[0], lower) and np.allclose(got[1], upper)):
            raise ValueError("TRAC-IK did not take the joint limits it was given")
        _check_fk(robot, self.joints, lambda values: pytracik.fk(solver, values), self.name)
        self.settings = (
            f"pytracik {_version('pytracik')} TRAC_IK {solve_type}, timeout {1e3 * timeout:g} ms, "
            f"eps {eps:.3g} per twist component (norm <= {TOLERANCE:g}), its own random restarts "
            "until the timeout, joint limits from feedback-ik's model (continuous joints unbounded), "
            f"chain {root} -> {robot.end_effector}"
        )

    def solve(self, target: pin.SE3, seed: FloatArray) -> FloatArray | None:
        """One ``pytracik.ik`` call; see :meth:`Peer.solve`."""
        x, y, z = target.translation
        quaternion = pin.Quaternion(target.rotation)
        answer = self._ik(
            self._solver,
            self.joints.from_ours(seed),
            x,
            y,
            z,
            quaternion.x,
            quaternion.y,
            quaternion.z,
            quaternion.w,
        )
        if answer[0] < 0:
            return None
        return self.joints.to_ours(answer[1:])


class RTBPeer(Peer):
    """The Robotics Toolbox for Python's C++ Levenberg-Marquardt (``ETS.ik_LM``, Chan's damping).

    The robot is read from the mesh-free URDF by ``URDF_read`` and the ETS runs from the
    URDF's root link to the end effector. RTB's ``tol`` bounds ``E = e^T e / 2`` (``e`` the
    position and angle-axis error), so ``tol = (1e-5)^2 / 2`` asks for ``|e| <= 1e-5``.

    Args:
        robot: The feedback-ik robot.
        ilimit: Iterations per search.
        slimit: Searches (the first from the seed, the others from random configurations).
        tol: RTB's bound on ``E``; default ``TOLERANCE**2 / 2``.
    """

    name = "rtb-lm"

    def __init__(self, robot: Any, ilimit: int = 30, slimit: int = 100, tol: float | None = None) -> None:
        try:
            import roboticstoolbox as rtb
            from roboticstoolbox.models.URDF.URDFRobot import URDF_read
        except ImportError as error:
            raise ImportError(
                "the rtb-lm peer needs roboticstoolbox-python: pip install roboticstoolbox-python"
            ) from error
        root, chain = _chain(robot.urdf_xml, robot.end_effector)
        joint_of_link = {joint.child: joint.name for joint in chain}
        with _mesh_free_urdf(robot) as path:
            start = time.perf_counter()
            links, name, _ = URDF_read(path)
            toolbox = rtb.Robot(links, name=name)
            ets = toolbox.ets(start=root, end=robot.end_effector)
            self.setup_s = time.perf_counter() - start
        # The joints along the ETS, base to tip, are the joint links on the way up from the tip.
        moving, link = [], toolbox.link_dict[robot.end_effector]
        while link is not None and link.name != root:
            if link.isjoint:
                moving.append(joint_of_link[link.name])
            link = link.parent
        self.joints = JointMap(robot, moving[::-1])
        if ets.n != len(self.joints.names):
            raise ValueError(f"RTB's ETS has {ets.n} joints, the URDF chain {len(self.joints.names)}")
        _check_fk(robot, self.joints, lambda values: ets.fkine(values).A, self.name)
        self._ets = ets
        self.ilimit, self.slimit = ilimit, slimit
        self.tol = 0.5 * TOLERANCE**2 if tol is None else tol
        self.settings = (
            f"roboticstoolbox-python {_version('roboticstoolbox-python')} ETS.ik_LM (C++), method chan, k 1, "
            f"tol {self.tol:.3g} on E = |e|^2/2, ilimit {ilimit}, slimit {slimit} (restarts from random "
            f"configurations), joint_limits=True (URDF limits), mask all six, chain {root} -> {robot.end_effector}"
        )

    def solve(self, target: pin.SE3, seed: FloatArray) -> FloatArray | None:
        """One ``ETS.ik_LM`` call; see :meth:`Peer.solve`."""
        answer = self._ets.ik_LM(
            target.homogeneous,
            q0=self.joints.from_ours(seed),
            ilimit=self.ilimit,
            slimit=self.slimit,
            tol=self.tol,
            joint_limits=True,
        )
        if not answer.success:
            return None
        return self.joints.to_ours(answer.q)


class EAIKPeer(Peer):
    """EAIK's analytic IK for 6R arms (``eaik.IK_URDF.UrdfRobot.IK``): every branch at once.

    EAIK's end-effector frame sits on the last joint with the base's orientation at zero; a
    constant transform, found and checked by forward kinematics when the peer is made, maps
    feedback-ik's end effector to it. EAIK ignores joint limits: each branch's angles are moved
    by multiples of 2 pi to the one within the limits nearest the seed, and :meth:`solve`
    returns, of the branches EAIK reports exact (not least-squares) that fit the limits, the
    nearest to the seed.

    Args:
        robot: The feedback-ik robot.
    """

    name = "eaik"

    def __init__(self, robot: Any) -> None:
        try:
            from eaik.IK_URDF import UrdfRobot
        except ImportError as error:
            raise ImportError("the eaik peer needs eaik: pip install eaik") from error
        _root, chain = _chain(robot.urdf_xml, robot.end_effector)
        names = _actuated(chain)
        kinds = {joint.kind for joint in chain if joint.kind != "fixed"}
        if len(names) != 6 or not kinds <= {"revolute", "continuous"}:
            raise ValueError(f"EAIK solves 6R arms; this chain has {len(names)} joints ({', '.join(sorted(kinds))})")
        actuated = sum(
            element.get("type", "fixed") not in ("fixed", "floating", "planar")
            for element in ElementTree.fromstring(robot.urdf_xml).findall("joint")
        )
        if actuated != 6:
            raise ValueError(f"EAIK's UrdfRobot takes every actuated joint of the URDF: {actuated}, not the arm's 6")
        self.joints = JointMap(robot, names)
        with _mesh_free_urdf(robot) as path:
            start = time.perf_counter()
            solver = UrdfRobot(str(path))
            self.setup_s = time.perf_counter() - start
        if not solver.hasKnownDecomposition():
            raise ValueError(f"EAIK knows no decomposition for this arm ({solver.getKinematicFamily()})")
        # EAIK's tip = ours times a constant offset: found at zero, checked on random configurations.
        zero = self.joints.to_ours(np.zeros(6))
        offset = robot.transform_frame_to_world(zero).inverse() * pin.SE3(np.asarray(solver.fwdKin(np.zeros(6))))
        inverse = offset.inverse().homogeneous
        _check_fk(robot, self.joints, lambda values: np.asarray(solver.fwdKin(values)) @ inverse, self.name)
        self._solver, self._offset = solver, offset
        self._lower, self._upper = self.joints.lower.tolist(), self.joints.upper.tolist()
        self.family = solver.getKinematicFamily()
        self._seconds: list[float] = []
        self._branches: list[int] = []
        self.settings = (
            f"eaik {_version('eaik')} UrdfRobot.IK ({self.family}), analytic, all branches; answer: the exact "
            "(not least-squares) branch within the joint limits (angles shifted by 2 pi to the limits) nearest "
            "the seed"
        )

    def solve(self, target: pin.SE3, seed: FloatArray) -> FloatArray | None:
        """One ``UrdfRobot.IK`` call and the choice of a branch; see :meth:`Peer.solve`."""
        start = time.perf_counter()
        solution = self._solver.IK((target * self._offset).homogeneous)
        self._seconds.append(time.perf_counter() - start)
        # Plain Python: on at most 16 branches of 6 angles it is several times faster than numpy.
        lower, upper = self._lower, self._upper
        reference = [
            min(max(v, lo), hi) for v, lo, hi in zip(self.joints.from_ours(seed).tolist(), lower, upper, strict=True)
        ]
        best, nearest, exact = None, math.inf, 0
        for branch, least_squares in zip(solution.Q.tolist(), solution.is_LS.tolist(), strict=True):
            if least_squares:
                continue
            exact += 1
            angles, distance = [], 0.0
            # Each angle moved by 2 pi k to the value nearest the seed, then by one turn into the
            # limits if it lies beyond them (one is enough: the seed is within them).
            for value, near, lo, hi in zip(branch, reference, lower, upper, strict=True):
                value = near + (value - near + math.pi) % _TURN - math.pi
                if value > hi:
                    value -= _TURN
                elif value < lo:
                    value += _TURN
                if not lo <= value <= hi:
                    break
                angles.append(value)
                distance += (value - near) ** 2
            else:
                if distance < nearest:
                    best, nearest = angles, distance
        self._branches.append(exact)
        if best is None:
            return None
        return self.joints.to_ours(best)

    def batch_seconds(self, targets: list[pin.SE3], threads: int) -> float:
        """The wall time [s] of one ``UrdfRobot.IK_batched`` call on ``targets``, their
        conversion to EAIK's frame included (its raw branches, unchecked: a floor for any
        batch that checks them)."""
        start = time.perf_counter()
        self._solver.IK_batched([(target * self._offset).homogeneous for target in targets], threads)
        return time.perf_counter() - start

    def reset_statistics(self) -> None:
        """Forget the timings of EAIK's calls."""
        self._seconds, self._branches = [], []

    def statistics(self) -> dict[str, Any]:
        """``all_branches_us``: EAIK's own call (every branch), mean and median; exact branches."""
        if not self._seconds:
            return {}
        return {
            "all_branches_us": 1e6 * statistics.fmean(self._seconds),
            "all_branches_median_us": 1e6 * statistics.median(self._seconds),
            "exact_branches_mean": statistics.fmean(self._branches),
        }


class IkpyPeer(Peer):
    """ikpy's ``Chain.inverse_kinematics_frame``: SciPy least squares within the URDF bounds.

    The chain is read from the mesh-free URDF along the path from its root link to the end
    effector, fixed joints inactive. Its settings are ikpy's defaults but for
    ``orientation_mode="all"``, without which ikpy solves for the position alone. ikpy returns
    an answer whether or not it converged: it reports no failure.

    Args:
        robot: The feedback-ik robot.
    """

    name = "ikpy"
    reports_failure = False

    def __init__(self, robot: Any) -> None:
        try:
            from ikpy.chain import Chain
        except ImportError as error:
            raise ImportError("the ikpy peer needs ikpy: pip install ikpy") from error
        root, chain = _chain(robot.urdf_xml, robot.end_effector)
        elements = [root]
        for joint in chain:
            elements += [joint.name, joint.child]
        mask = [False] + [joint.kind != "fixed" for joint in chain]
        self.joints = JointMap(robot, _actuated(chain))
        with _mesh_free_urdf(robot) as path, warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # fixed joints with an <axis>: ignored, as they should be
            start = time.perf_counter()
            ikpy_chain = Chain.from_urdf_file(str(path), base_elements=elements, active_links_mask=mask)
            self.setup_s = time.perf_counter() - start
        if len(ikpy_chain.links) != len(mask):
            raise ValueError(f"ikpy's chain has {len(ikpy_chain.links)} links, the URDF path {len(mask)}")
        self._chain, self._active = ikpy_chain, np.flatnonzero(mask)
        self._full = np.zeros(len(mask))
        _check_fk(robot, self.joints, lambda values: ikpy_chain.forward_kinematics(self._to_full(values)), self.name)
        self.settings = (
            f"ikpy {_version('ikpy')} inverse_kinematics_frame, orientation_mode='all', numpy backend, "
            "scipy least_squares with ikpy's default tol and budget, no regularization, URDF bounds, "
            "no restarts, seed = the given seed; no failure flag"
        )

    def _to_full(self, values: FloatArray) -> FloatArray:
        full = self._full.copy()
        full[self._active] = values
        return full

    def solve(self, target: pin.SE3, seed: FloatArray) -> FloatArray | None:
        """One ``inverse_kinematics_frame`` call; see :meth:`Peer.solve`."""
        answer = self._chain.inverse_kinematics_frame(
            target.homogeneous, initial_position=self._to_full(self.joints.from_ours(seed)), orientation_mode="all"
        )
        return self.joints.to_ours(np.asarray(answer)[self._active])


PEERS: dict[str, Callable[[Any], Peer]] = {
    "trac-ik": TracIKPeer,
    "rtb-lm": RTBPeer,
    "eaik": EAIKPeer,
    "ikpy": IkpyPeer,
}
"""Peer name -> factory taking a feedback-ik robot."""


def make_peer(name: str, robot: Any) -> Peer:
    """Build the peer ``name`` for ``robot`` (its set-up time in :attr:`Peer.setup_s`).

    Args:
        name: A key of :data:`PEERS`.
        robot: The feedback-ik robot.

    Returns:
        The peer, ready to solve.

    Raises:
        ImportError: If the peer's library is not installed.
        ValueError: If the name is unknown or the peer cannot handle this robot.
    """
    if name not in PEERS:
        raise ValueError(f"unknown peer {name!r}; known: {', '.join(PEERS)}")
    with _stdout_to_stderr():  # KDL's warnings (C++ std::cout) kept off our standard output (--json)
        return PEERS[name](robot)


def pose_error(robot: Any, q: FloatArray, target: pin.SE3) -> float:
    """feedback-ik's check: ``|log6(T(q)^-1 T*)|`` of the end effector."""
    return float(np.linalg.norm(pin.log6(robot.transform_frame_to_world(q).actInv(target)).vector))


def run_peer(peer: Peer, robot: Any, targets: Sequence[pin.SE3], seed: FloatArray) -> dict[str, Any]:
    """Time ``peer.solve`` on every target from ``seed`` and check each answer by our FK.

    Each call is timed alone by ``time.perf_counter`` around it; nothing is warmed up or left
    out. The check (``pose_error <= 1e-5``) runs outside the timing.

    Args:
        peer: The peer, built for ``robot``.
        robot: The feedback-ik robot.
        targets: End-effector poses in the world frame.
        seed: The seed of every call, in feedback-ik's configuration.

    Returns:
        ``peer``, ``settings``, ``samples``, ``success_rate`` (percent passing our check),
        ``claimed_rate`` (percent the library reported solved; ``None`` if it reports no
        failure), ``false_claims`` (claimed but failing our check), ``mean_ms``,
        ``median_ms``, ``p99_ms``, ``max_ms``, ``outside_limits`` (answers passing our check
        but beyond feedback-ik's joint limits), ``setup_s``, and the peer's own statistics.
    """
    peer.reset_statistics()
    seconds, answers = time_peer(peer, targets, seed)
    return summarize(peer, robot, targets, seconds, answers)


def time_peer(peer: Peer, targets: Sequence[pin.SE3], seed: FloatArray) -> tuple[FloatArray, list[FloatArray | None]]:
    """Each ``peer.solve`` call on ``targets``, timed alone by ``time.perf_counter`` around it:
    the wall times [s] and the answers (for :func:`summarize`; a benchmark may interleave
    chunks of targets between libraries, so that the machine's load falls on all alike)."""
    seed = np.asarray(seed, dtype=float)
    seconds = np.empty(len(targets))
    answers: list[FloatArray | None] = []
    for k, target in enumerate(targets):
        start = time.perf_counter()
        answer = peer.solve(target, seed)
        seconds[k] = time.perf_counter() - start
        answers.append(answer)
    return seconds, answers


def summarize(
    peer: Peer, robot: Any, targets: Sequence[pin.SE3], seconds: FloatArray, answers: list[FloatArray | None]
) -> dict[str, Any]:
    """:func:`run_peer`'s row from the timings and answers of :func:`time_peer`."""
    claimed = [answer is not None for answer in answers]
    passed = [
        answer is not None and pose_error(robot, answer, target) <= TOLERANCE
        for answer, target in zip(answers, targets, strict=True)
    ]
    lower, upper = robot.model.lowerPositionLimit - _LIMIT_SLACK, robot.model.upperPositionLimit + _LIMIT_SLACK
    outside = sum(
        ok and not bool(np.all((answer >= lower) & (answer <= upper)))
        for answer, ok in zip(answers, passed, strict=True)
    )
    count = len(targets)
    milliseconds = 1e3 * seconds
    return {
        "peer": peer.name,
        "settings": peer.settings,
        "samples": count,
        "success_rate": 100.0 * sum(passed) / count,
        "claimed_rate": 100.0 * sum(claimed) / count if peer.reports_failure else None,
        "false_claims": sum(c and not p for c, p in zip(claimed, passed, strict=True))
        if peer.reports_failure
        else None,
        "mean_ms": float(milliseconds.mean()),
        "median_ms": float(np.median(milliseconds)),
        "p99_ms": float(np.percentile(milliseconds, 99)),
        "max_ms": float(milliseconds.max()),
        "outside_limits": outside,
        "setup_s": peer.setup_s,
        **peer.statistics(),
    }


@contextlib.contextmanager
def _stdout_to_stderr() -> Iterator[None]:
    """Send what is written to the standard output, by Python or by compiled code, to stderr."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        with contextlib.redirect_stdout(sys.stderr):
            yield
    finally:
        sys.stdout.flush()
        ctypes.CDLL(None).fflush(None)  # the C library's buffer too, where std::cout writes
        os.dup2(saved, 1)
        os.close(saved)


def load_benchmark_robot(name: str) -> Any:
    """A feedback-ik robot by name; ``"iiwa"`` is pybullet's KUKA iiwa (``pybullet_data``)."""
    import feedback_ik as fik

    if name == "iiwa":
        import pybullet_data

        path = os.path.join(pybullet_data.getDataPath(), "kuka_iiwa", "model.urdf")
        return fik.load_urdf(path, end_effector="lbr_iiwa_link_7")
    return fik.load_robot(name)


def main(argv: list[str] | None = None) -> int:
    """Every available peer on each robot's random reachable targets: one JSON line each."""
    from feedback_ik.limits import nominal_configuration

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("robots", nargs="*", default=["ur5", "panda"], help="robot names; default: ur5 panda")
    parser.add_argument("--samples", type=int, default=200, help="targets per robot; default: 200")
    parser.add_argument("--ikpy-samples", type=int, default=20, help="the first N targets for ikpy; default: 20")
    parser.add_argument("--peers", nargs="*", default=list(PEERS), help=f"default: {' '.join(PEERS)}")
    parser.add_argument("--seed", type=int, default=0, help="random generator seed of the targets; default: 0")
    args = parser.parse_args(argv)
    for robot_name in args.robots:
        robot = load_benchmark_robot(robot_name)
        rng = np.random.default_rng(args.seed)
        targets = [robot.transform_frame_to_world(robot.random_configuration(rng)) for _ in range(args.samples)]
        seed = nominal_configuration(robot)
        for peer_name in args.peers:
            try:
                with _stdout_to_stderr():  # KDL's warnings (C++ std::cout) kept off the JSON lines
                    peer = make_peer(peer_name, robot)
            except (ImportError, ValueError) as error:
                print(json.dumps({"robot": robot_name, "peer": peer_name, "error": str(error)}), flush=True)
                continue
            subset = targets[: args.ikpy_samples] if peer_name == "ikpy" else targets
            print(json.dumps({"robot": robot_name, **run_peer(peer, robot, subset, seed)}), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
