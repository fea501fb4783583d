"""One kinematics pass per step: the context that every task reads from.

At each step the loop needs, for every task of the stack, frame placements and frame
Jacobians, and for a centre-of-mass task the centre of mass and its Jacobian. Pinocchio
computes them all from one pass over the model:

* ``computeJointJacobians(model, data, q)``: forward kinematics and every joint's
  Jacobian, once (or, when the tasks name one frame and no centre of mass, the one call
  ``computeFrameJacobian`` for that frame, which walks only its chain: the call the compiled
  stage makes, so that the numpy step, its oracle, sees the same numbers);
* ``updateFramePlacement`` and ``getFrameJacobian`` for each frame a task names (cheap reads
  of that pass);
* ``jacobianCenterOfMass(model, data, False)`` when a task asks for the centre of mass (it
  reuses the joint Jacobians of the pass).

Every frame Jacobian is given in :data:`FRAME_JACOBIAN_REFERENCE`, ``LOCAL_WORLD_ALIGNED``:
the 6 x nv Jacobian of the frame's velocity (linear part first) at the frame's origin, in
world axes. A context caches each quantity the first time a task asks for it within a step,
so two tasks on one frame share it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .robot import Robot

FloatArray = NDArray[np.float64]

#: The Pinocchio frame in which every task wants the frame Jacobian.
FRAME_JACOBIAN_REFERENCE = pin.LOCAL_WORLD_ALIGNED


def frame_jacobian_calls(model: pin.Model) -> tuple[Callable[..., FloatArray], Callable[..., FloatArray]]:
    """Pinocchio's ``computeFrameJacobian`` and ``getFrameJacobian`` for a model, returning
    ``6 x nv`` matrices whatever ``nv`` is: for ``nv = 1`` Pinocchio returns a ``(6,)`` vector,
    which these reshape (for ``nv > 1`` they are Pinocchio's own functions, at no cost)."""
    if model.nv != 1:
        return pin.computeFrameJacobian, pin.getFrameJacobian

    def compute(*arguments: object) -> FloatArray:
        return pin.computeFrameJacobian(*arguments).reshape(6, 1)

    def get(*arguments: object) -> FloatArray:
        return pin.getFrameJacobian(*arguments).reshape(6, 1)

    return compute, get


class KinematicsContext:
    """The kinematics of one configuration, computed once and read by every task.

    Args:
        robot: The robot; the context owns a data buffer of its own (``model.createData()``),
            so that two contexts on one robot never share state.
        frames: The frames the tasks will ask for; their indices are looked up once here.
        center_of_mass: Whether a task needs the centre of mass.

    Attributes:
        robot: The robot.
        model: Its Pinocchio model.
        data: The context's own Pinocchio data.
        q: The configuration of the last :meth:`update`.
    """

    def __init__(self, robot: Robot, frames: Iterable[str] = (), center_of_mass: bool = False) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.frame_ids: dict[str, int] = {frame: robot.frame_id(frame) for frame in frames}
        self.center_of_mass_wanted = center_of_mass
        # One frame and no centre of mass: one computeFrameJacobian per pass.
        self._single = next(iter(self.frame_ids)) if len(self.frame_ids) == 1 and not center_of_mass else None
        self._full_pass = False
        self._all_placements = False
        self.q: FloatArray = np.array(robot.home)
        self._compute_frame_jacobian, self._get_frame_jacobian = frame_jacobian_calls(robot.model)
        self._placements: dict[str, pin.SE3] = {}
        self._jacobians: dict[str, FloatArray] = {}
        self._com: tuple[FloatArray, FloatArray] | None = None

    @property
    def whole_model_pass(self) -> bool:
        """Whether :meth:`update` runs ``computeJointJacobians`` (more than one frame, or the
        centre of mass), so that every frame can be read from :attr:`data` directly."""
        return self._single is None

    def update(self, q: FloatArray, jacobians: bool = True) -> None:
        """Run the kinematics pass at ``q``: forward kinematics and the joint Jacobians.

        Args:
            q: The configuration.
            jacobians: ``False`` runs forward kinematics alone, for reading placements (the
                Jacobians are then computed if a task still asks for one).
        """
        self.q = q
        self._placements.clear()
        self._jacobians.clear()
        self._com = None
        if not jacobians:
            pin.forwardKinematics(self.model, self.data, q)
            self._all_placements, self._full_pass = True, False
            return
        frame = self._single
        if frame is None:
            pin.computeJointJacobians(self.model, self.data, q)
            self._all_placements, self._full_pass = True, True
            return
        frame_id = self.frame_ids[frame]
        self._jacobians[frame] = self._compute_frame_jacobian(
            self.model, self.data, q, frame_id, FRAME_JACOBIAN_REFERENCE
        )
        self._placements[frame] = pin.updateFramePlacement(self.model, self.data, frame_id)
        self._all_placements, self._full_pass = False, False

    def _ensure_full_pass(self) -> None:
        """Run the whole-model pass when a task asks for what the last pass lacks."""
        if not self._full_pass:
            pin.computeJointJacobians(self.model, self.data, self.q)
            self._all_placements, self._full_pass = True, True

    def frame_id(self, frame: str) -> int:
        """The Pinocchio index of a frame, looked up once."""
        frame_id = self.frame_ids.get(frame)
        if frame_id is None:
            frame_id = self.frame_ids[frame] = self.robot.frame_id(frame)
        return frame_id

    def transform_frame_to_world(self, frame: str) -> pin.SE3:
        """The pose of ``frame`` in the world at :attr:`q`."""
        placement = self._placements.get(frame)
        if placement is None:
            if not self._all_placements:
                self._ensure_full_pass()
            placement = self._placements[frame] = pin.updateFramePlacement(self.model, self.data, self.frame_id(frame))
        return placement

    def frame_jacobian(self, frame: str) -> FloatArray:
        """The 6 x nv world-aligned Jacobian of ``frame`` at :attr:`q` (see the module docstring)."""
        jacobian = self._jacobians.get(frame)
        if jacobian is None:
            self._ensure_full_pass()
            self.transform_frame_to_world(frame)  # getFrameJacobian reads the frame's placement
            jacobian = self._jacobians[frame] = self._get_frame_jacobian(
                self.model, self.data, self.frame_id(frame), FRAME_JACOBIAN_REFERENCE
            )
        return jacobian

    def center_of_mass(self) -> tuple[FloatArray, FloatArray]:
        """``(c, J_c)``: the centre of mass in the world [m] and its 3 x nv Jacobian."""
        if self._com is None:
            self._ensure_full_pass()
            jacobian = np.array(pin.jacobianCenterOfMass(self.model, self.data, False)).reshape(3, self.model.nv)
            self._com = (np.array(self.data.com[0]), jacobian)
        return self._com
