"""The paper's neural-network baseline: an MLP trained offline on forward kinematics,
evaluated open loop along the trajectory (optional extra ``nn``: scikit-learn).

Training budget (the defaults): 20,000 configurations drawn uniformly in a joint-space box
that covers the trajectory (for the SCARA run, theta1 in [0.7, 1.45], theta2 in [0.05, 1.0],
so one elbow branch, d3 in [1.8, 3.0], theta4 in [1.0, 2.1]), their task coordinates by
Pinocchio's forward kinematics as inputs, the configurations as outputs, both standardised;
a 2 x 64 tanh MLP, 300 epochs of Adam. About 17 s on this project's 2-core machine.
Evaluation: ``q(t) = MLP(x_d(t))``, clamped to the joint limits, with no feedback at all.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from feedback_ik.exceptions import FeedbackIKError, InvalidParameterError
from feedback_ik.kinematics import KinematicsContext
from feedback_ik.results import TrackingResult
from feedback_ik.robot import Robot
from feedback_ik.tasks import PoseTask, Task
from feedback_ik.trajectories import VectorTrajectory

from .common import result_from_configurations

FloatArray = NDArray[np.float64]

#: The joint box that covers the SCARA's paper trajectory (theta1, theta2, d3, theta4).
SCARA_TRAINING_BOX = ((0.7, 0.05, 1.8, 1.0), (1.45, 1.0, 3.0, 2.1))


@dataclass
class NeuralIK:
    """An MLP from task coordinates to joint configurations.

    Attributes:
        model: The trained ``sklearn.neural_network.MLPRegressor``.
        training_seconds: Wall time of the training [s].
        samples: Training set size.
    """

    model: Any
    input_mean: FloatArray
    input_scale: FloatArray
    output_mean: FloatArray
    output_scale: FloatArray
    training_seconds: float
    samples: int

    def predict(self, coordinates: FloatArray) -> FloatArray:
        """Joint configurations for ``(N, d)`` task coordinates."""
        scaled = (np.atleast_2d(coordinates) - self.input_mean) / self.input_scale
        return self.model.predict(scaled) * self.output_scale + self.output_mean


def train_neural_ik(
    robot: Robot,
    task: Task,
    box: tuple[ArrayLike, ArrayLike],
    samples: int = 20_000,
    epochs: int = 300,
    hidden: tuple[int, ...] = (64, 64),
    seed: int = 0,
) -> NeuralIK:
    """Train the MLP on forward kinematics of configurations drawn in ``box``.

    Raises:
        FeedbackIKError: if scikit-learn is not installed, or the task is a pose task.
    """
    try:
        from sklearn.exceptions import ConvergenceWarning
        from sklearn.neural_network import MLPRegressor
    except ImportError as error:
        raise FeedbackIKError("the NN baseline needs the 'nn' extra: pip install -e './bench[nn]'") from error
    if isinstance(task, PoseTask) or robot.nq != robot.nv:
        raise FeedbackIKError("the NN baseline maps vector task coordinates to plain joint vectors (the SCARA run)")
    low, high = (np.asarray(b, dtype=float) for b in box)
    if low.shape != (robot.nq,) or high.shape != (robot.nq,) or np.any(low >= high):
        raise InvalidParameterError(f"training box must be two ({robot.nq},) bounds with low < high, got {box}")
    rng = np.random.default_rng(seed)
    configurations = rng.uniform(low, high, size=(samples, robot.nq))
    context = KinematicsContext(robot, task.frames)
    coordinates = []
    for configuration in configurations:
        context.update(configuration)
        coordinates.append(task.coordinates(context))
    coordinates = np.array(coordinates)
    network = NeuralIK(
        model=MLPRegressor(
            hidden_layer_sizes=hidden,
            activation="tanh",
            max_iter=epochs,
            random_state=seed,
            tol=1e-7,
            n_iter_no_change=30,
        ),
        input_mean=coordinates.mean(axis=0),
        input_scale=coordinates.std(axis=0) + 1e-12,
        output_mean=configurations.mean(axis=0),
        output_scale=configurations.std(axis=0) + 1e-12,
        training_seconds=0.0,
        samples=samples,
    )
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)  # a fixed epoch budget, on purpose
        network.model.fit(
            (coordinates - network.input_mean) / network.input_scale,
            (configurations - network.output_mean) / network.output_scale,
        )
    network.training_seconds = time.perf_counter() - start
    return network


def run_neural(
    robot: Robot, task: Task, trajectory: VectorTrajectory, network: NeuralIK, dt: float = 1e-3
) -> TrackingResult:
    """Evaluate the network open loop along the trajectory; the time per step is one
    single-sample prediction, as an online use would make."""
    t = trajectory.sample_times(dt)
    targets = np.asarray(trajectory.positions(t), dtype=float)
    start = time.perf_counter()
    rows = [network.predict(target[None, :])[0] for target in targets]
    seconds = time.perf_counter() - start
    q = np.clip(np.array(rows), robot.lower_limits, robot.upper_limits)
    return result_from_configurations(robot, task, trajectory, t, q, "nn (mlp)", seconds * (t.size - 1) / t.size, dt)
