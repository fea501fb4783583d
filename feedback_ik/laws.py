"""Feedback laws: the paper's PD + sliding mode (eq. 14-19), and plain P and PD laws.

A law maps the task-space error ``e`` (eq. 17) and its rate ``de/dt`` (eq. 18) to a
task-space command ``u``. The loop then moves the joints by ``dq/dt = M(q) u`` (see
:mod:`feedback_ik.maps`), and the error rate is itself a function of ``u``:

    de/dt = dx_d/dt - J_x dq/dt = c - A u,     A = J_x M   (m x m),

where ``c`` is the reference rate. A law with a derivative term is therefore an *algebraic
loop*: ``u`` appears on both sides. Taking ``de/dt`` from the previous step instead makes
explicit Euler diverge at the paper's gains (``kd * ||A|| > 1`` on the SCARA), so every law
here resolves the loop exactly, at every step, through :meth:`BoundLaw.resolve`.

Discretisation. :meth:`FeedbackLaw.bind` with a control period ``dt`` returns the law as
the discrete loop applies it: evaluated at the step's midpoint error
``e + (dt / 2) de/dt`` rather than at ``e``, which is the trapezoidal rule on the error
dynamics (second-order accurate, and A-stable on their linear part). Since ``de/dt`` is
constant over a step, this only changes the gains: ``kd -> kd + kp dt / 2`` and, for the
sliding surface, ``beta -> beta / (1 + beta dt / 2)``, ``phi -> phi / (1 + beta dt / 2)``.
``bind(dim)`` without ``dt`` is the continuous-time law.

Gains are per task axis. Each is a scalar (the same on every axis), a sequence of ``m``
values, or an ``m x m`` diagonal matrix such as the paper's ``500 * I_4``. Their units
follow from ``u``, which has the units of a task-space rate: ``kp`` and ``beta`` are in
[1/s], ``kd`` is dimensionless, ``H`` is in task units per second, and ``phi`` (the
boundary-layer width of the sliding surface ``s``) is in task units per second.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import eigenpy
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .checks import LARGEST, check_flag, check_text, real_array
from .exceptions import InvalidParameterError, ShapeMismatchError, SolverError

FloatArray = NDArray[np.float64]
GainLike = float | ArrayLike


def per_axis(name: str, value: GainLike, dim: int, minimum: float = 0.0, strict: bool = False) -> FloatArray:
    """Validate a gain and broadcast it to one value per task axis.

    Args:
        name: The gain's name, for messages.
        value: A scalar, ``dim`` values, or a ``dim x dim`` diagonal matrix.
        dim: The task dimension ``m``.
        minimum: The smallest allowed value.
        strict: Whether ``minimum`` itself is excluded.

    Returns:
        A float64 array of shape ``(dim,)``.

    Raises:
        ShapeMismatchError: if the shape is none of the three accepted ones, or a matrix
            has off-diagonal terms.
        InvalidParameterError: if a value is not finite or is below ``minimum``.
    """
    array = real_array(value, f"gain {name}")
    if array.ndim == 0:
        array = np.full(dim, float(array))
    elif array.shape == (dim, dim):
        off_diagonal = array - np.diag(np.diag(array))
        if np.any(off_diagonal != 0.0):
            raise ShapeMismatchError(
                f"gain {name} must be diagonal (per-axis); got a {dim}x{dim} matrix with "
                f"off-diagonal terms (largest {np.abs(off_diagonal).max():.3g})"
            )
        array = np.diag(array).copy()
    elif array.shape != (dim,):
        raise ShapeMismatchError(
            f"gain {name} has shape {array.shape}; expected a scalar, ({dim},) or ({dim}, {dim}) "
            f"for a task of dimension {dim}"
        )
    bad = array <= minimum if strict else array < minimum
    if np.any(bad):
        relation = ">" if strict else ">="
        raise InvalidParameterError(f"gain {name} must be {relation} {minimum} on every axis, got {array}")
    if strict and np.any(array < 1.0 / LARGEST):
        raise InvalidParameterError(f"gain {name} must be at least {1.0 / LARGEST:g} on every axis, got {array}")
    return array


def solve_spd(matrix: FloatArray, rhs: FloatArray) -> FloatArray:
    """Solve a small symmetric positive-definite system by Eigen's Cholesky (through eigenpy,
    which Pinocchio ships): a few times cheaper than ``numpy.linalg.solve`` at this size."""
    return eigenpy.LLT(matrix).solve(rhs).reshape(-1)


def per_axis_flag(name: str, value: bool | ArrayLike, dim: int) -> FloatArray:
    """A switch for every axis: ``True``/``False`` for all, or ``dim`` values of 0 or 1.

    Raises:
        InvalidParameterError: for other values.
        ShapeMismatchError: for a size other than ``dim``.
    """
    if isinstance(value, bool | np.bool_):
        return np.full(dim, float(value))
    array = real_array(value, name)
    if array.shape != (dim,):
        raise ShapeMismatchError(f"{name} must be True, False or {dim} values of 0 or 1, got shape {array.shape}")
    if not np.all((array == 0.0) | (array == 1.0)):
        raise InvalidParameterError(f"{name} must be True, False or per-axis values of 0 or 1, got {array}")
    return array


def linear_axis_parameters(kp: FloatArray, kd: FloatArray, feedforward: FloatArray) -> dict[str, FloatArray]:
    """:meth:`BoundLaw.axis_parameters` of a linear law ``u = kp e + kd de/dt + feedforward c``
    (no sliding part: ``beta = H = 0``)."""
    zero = np.zeros(kp.size)
    return {"r_gain": kp, "feedforward": feedforward, "beta": zero, "kd": kd, "H": zero, "phi": zero + 1.0}


class BoundLaw(ABC):
    """A law bound to a task dimension, with its gains validated as per-axis arrays.

    Attributes:
        dim: The task dimension ``m``.
        rate_free: Whether ``u`` does not depend on the error rate (no algebraic loop): the
            stack then knows ``u`` before it solves any other level.
    """

    dim: int
    rate_free: bool = False

    @abstractmethod
    def resolve(self, e: FloatArray, c: FloatArray, A: FloatArray) -> FloatArray:
        """Solve the closed loop for the command ``u``.

        Args:
            e: The error ``x_d - x`` (eq. 17), shape ``(m,)``.
            c: The reference rate, ``dx_d/dt`` as seen by the error, shape ``(m,)``.
            A: ``J_x M``, shape ``(m, m)``, symmetric positive semi-definite.

        Returns:
            ``u`` such that the law holds with ``de/dt = c - A u`` (eq. 18).
        """

    def reset(self) -> None:  # noqa: B027 - a hook: only laws with a warm start override it
        """Forget what earlier steps left behind (a warm start), so that a new run does not
        depend on the runs before it. Laws without such state have nothing to do."""

    def axis_parameters(self) -> dict[str, FloatArray]:
        """The law per axis in the common form of every law here,

            u = r_gain e + feedforward c + f(s),   f(s) = kd s + H sat(s / phi),   s = beta e + de/dt,

        as arrays of ``dim`` values keyed ``r_gain, feedforward, beta, kd, H, phi``, so that
        the laws of the tasks of one level combine into one law (:func:`concatenate`)."""
        raise NotImplementedError(
            f"{type(self).__name__} gives no per-axis parameters, so it cannot share a level with other tasks"
        )

    def scaled(self, factor: float) -> BoundLaw:
        """The same law acting on task coordinates scaled by ``factor`` (a task's
        ``sqrt(weight)``): ``u -> factor u`` for ``e -> factor e``. Linear laws are
        unchanged; a sliding law scales ``H`` and ``phi``."""
        return self


class FeedbackLaw(ABC):
    """A task-space feedback law; :meth:`bind` validates it for one task dimension."""

    name: str

    def __post_init__(self) -> None:
        check_text(self.name, f"{type(self).__name__} name")

    @abstractmethod
    def bind(self, dim: int, dt: float | None = None) -> BoundLaw:
        """Validate the gains for a task of dimension ``dim`` and return the resolver.

        Args:
            dim: The task dimension ``m``.
            dt: The control period [s] of a discrete loop, or ``None`` for the
                continuous-time law (see the module docstring).
        """


@dataclass(frozen=True)
class ProportionalLaw(FeedbackLaw):
    """``u = kp e (+ c)``: proportional feedback with optional velocity feed-forward.

    With the damped least-squares map and feed-forward this is the classic closed-loop
    inverse kinematics (CLIK) ``dq/dt = J^+ (dx_d/dt + kp e)``.

    The default ``kp = 200`` [1/s] gives a 5 ms time constant with the DLS map (``A = I``)
    and keeps the Jacobian transpose map (``A = J J^T``) converging along its weak
    directions; the midpoint discretisation keeps it stable at any ``dt``.

    Attributes:
        kp: Proportional gain [1/s].
        feedforward: Whether to add the reference rate ``c``.
        midpoint: Whether the discrete law acts on the step's midpoint error (second order,
            see the module docstring); ``False`` applies ``u = kp e_k``, which has no
            algebraic loop (explicit Euler on the error: stable for ``kp dt < 2``). The
            null-space posture uses it, and so does the pose solve, whose ``kp dt = 1``
            makes the step a Newton step.
    """

    kp: GainLike = 200.0
    feedforward: bool = True
    midpoint: bool = True
    name: str = "p"

    def bind(self, dim: int, dt: float | None = None) -> BoundLaw:
        kp = per_axis("kp", self.kp, dim)
        if dt is None or not check_flag(self.midpoint, "ProportionalLaw midpoint"):
            return RateFreeProportional(dim, kp, self.feedforward)
        # At the midpoint error the P law gains a derivative term, kd = kp dt / 2.
        return LinearResolver(dim, kp, 0.5 * dt * kp, self.feedforward)


class RateFreeProportional(BoundLaw):
    """``u = kp e (+ c)``: no dependence on the error rate, so no loop to solve."""

    rate_free = True

    def __init__(self, dim: int, kp: FloatArray, feedforward: bool | FloatArray) -> None:
        self.dim, self.kp = dim, kp
        self.feedforward = per_axis_flag("feedforward", feedforward, dim)
        self._any_feedforward = bool(np.any(self.feedforward))

    @property
    def uniform_gain(self) -> float | None:
        """``kp`` when it is the same on every axis and there is no feed-forward, else ``None``."""
        if not self._any_feedforward and np.all(self.kp == self.kp[0]):
            return float(self.kp[0])
        return None

    def resolve(self, e: FloatArray, c: FloatArray, A: FloatArray | None = None) -> FloatArray:
        u = self.kp * e
        return u + self.feedforward * c if self._any_feedforward else u

    def axis_parameters(self) -> dict[str, FloatArray]:
        return linear_axis_parameters(self.kp, np.zeros(self.dim), self.feedforward)


@dataclass(frozen=True)
class PDLaw(FeedbackLaw):
    """``u = kp e + kd de/dt (+ c)`` with ``de/dt = c - A u``, solved exactly:

        (I + K_d A) u = kp e + kd c (+ c).

    The defaults are the PD part of the paper's PD+SMC law, ``kp = 500 I``, ``kd = 10 I``.

    Attributes:
        kp: Proportional gain [1/s].
        kd: Derivative gain [-].
        feedforward: Whether to add the reference rate ``c``.
    """

    kp: GainLike = 500.0
    kd: GainLike = 10.0
    feedforward: bool = True
    name: str = "pd"

    def bind(self, dim: int, dt: float | None = None) -> BoundLaw:
        kp, kd = per_axis("kp", self.kp, dim), per_axis("kd", self.kd, dim)
        return LinearResolver(dim, kp, kd if dt is None else kd + 0.5 * dt * kp, self.feedforward)


class LinearResolver(BoundLaw):
    """The loop of a linear law, ``(I + K_d A) u = kp e + kd c (+ c)``, solved exactly.

    ``feedforward`` is a flag, or one 0/1 value per axis."""

    def __init__(self, dim: int, kp: FloatArray, kd: FloatArray, feedforward: bool | FloatArray) -> None:
        self.dim, self.kp, self.kd = dim, kp, kd
        self.feedforward = per_axis_flag("feedforward", feedforward, dim)
        self._any_feedforward = bool(np.any(self.feedforward))
        self._positive_kd = bool(np.all(kd > 0.0))
        self._inverse_kd = np.diag(1.0 / kd) if self._positive_kd else None

    @property
    def uniform_gains(self) -> tuple[float, float, float] | None:
        """``(kp, kd, feedforward)`` when the gains are the same on every axis, else ``None``."""
        if (
            np.all(self.kp == self.kp[0])
            and np.all(self.kd == self.kd[0])
            and np.all(self.feedforward == self.feedforward[0])
        ):
            return float(self.kp[0]), float(self.kd[0]), float(self.feedforward[0])
        return None

    def axis_parameters(self) -> dict[str, FloatArray]:
        return linear_axis_parameters(self.kp, self.kd, self.feedforward)

    def resolve(self, e: FloatArray, c: FloatArray, A: FloatArray) -> FloatArray:
        rhs = self.kp * e + self.kd * c
        if self._any_feedforward:
            rhs = rhs + self.feedforward * c
        if self._positive_kd:
            # (I + K_d A) u = rhs  <=>  (K_d^-1 + A) u = K_d^-1 rhs, symmetric positive definite.
            return solve_spd(self._inverse_kd + A, rhs / self.kd)
        return np.linalg.solve(np.eye(self.dim) + self.kd[:, None] * A, rhs)


@dataclass(frozen=True)
class PDSMCLaw(FeedbackLaw):
    """The paper's PD + sliding-mode law, eq. (14)-(19):

        u = kp e + kd de/dt + H sat(s / phi),     s = beta e + de/dt,

    with ``sat`` the unit saturation (linear inside the boundary layer ``|s| <= phi``).

    The defaults are the paper's gains, ``kp = H = 500 I``, ``kd = 10 I``, ``phi = 0.01``.
    The paper does not give ``beta``; the default is ``beta = kp / kd = 50`` [1/s]. With
    that choice ``kp e + kd de/dt = kd s``, so the whole law is a function of the sliding
    variable alone, ``u = kd s + H sat(s / phi)``: the PD part and the switching part push
    toward the same surface ``s = 0``, on which the error decays as ``exp(-beta t)``. Inside
    and outside the boundary layer the resolved loop then has the same time constant,
    ``1 / beta = 20 ms``, which keeps the discrete loop well damped at ``dt`` up to tens of
    milliseconds.

    Attributes:
        kp: Proportional gain [1/s].
        kd: Derivative gain [-]; must be positive (it makes the law strictly monotone in
            the error rate, which is what guarantees a unique solution of the loop).
        H: Switching gain [task units / s].
        phi: Boundary-layer width of ``s`` [task units / s].
        beta: Slope of the sliding surface [1/s]; ``None`` means ``kp / kd``.
        feedforward: Whether to add the reference rate ``c`` to ``u`` (the paper does not).
    """

    kp: GainLike = 500.0
    kd: GainLike = 10.0
    H: GainLike = 500.0
    phi: GainLike = 0.01
    beta: GainLike | None = None
    feedforward: bool = False
    name: str = "pd-smc"

    def bind(self, dim: int, dt: float | None = None) -> BoundLaw:
        kp = per_axis("kp", self.kp, dim)
        kd = per_axis("kd", self.kd, dim, strict=True)
        beta = kp / kd if self.beta is None else per_axis("beta", self.beta, dim)
        phi = per_axis("phi", self.phi, dim, strict=True)
        if dt is not None:
            # The law at the midpoint error e + (dt/2) de: s = beta e + (1 + beta dt/2) de.
            stretch = 1.0 + 0.5 * dt * beta
            kd, beta, phi = kd + 0.5 * dt * kp, beta / stretch, phi / stretch
        return SlidingModeResolver(
            kp=kp, kd=kd, H=per_axis("H", self.H, dim), phi=phi, beta=beta, feedforward=self.feedforward
        )


class SlidingModeResolver(BoundLaw):
    """Exact, always-convergent solution of the PD+SMC algebraic loop.

    Write ``u = r + y`` with ``r = (kp - kd beta) e (+ c)``. Then ``y = f(s)`` with
    ``f(s) = kd s + H sat(s / phi)`` applied per axis, and ``s = beta e + c - A u``. So
    ``y`` solves

        f^-1(y) + A y = b,     b = beta e + c - A r.

    ``f`` is strictly increasing and piecewise linear (slope ``kd + H / phi`` inside the
    layer, ``kd`` outside), so ``f^-1`` is continuous, strictly increasing and piecewise
    linear, and the equation is the gradient of the strictly convex, C1, piecewise-quadratic

        Phi(y) = sum_i F_i(y_i) + 1/2 y' A y - b' y,     F_i' = f_i^-1,

    for any symmetric positive semi-definite ``A``, singular ones included. The unique
    solution is found by an active-set (semismooth) Newton method: guess which axes are in
    the layer, solve the linear system of that piece, and accept it if the guess holds;
    otherwise take an Armijo step on ``Phi`` and guess again from the new point. The
    iteration decreases ``Phi`` monotonically and, the pieces being finitely many, ends on
    the exact solution. The guess is warm-started from the previous call, so a tracking
    run typically needs one linear solve per step.

    Attributes:
        iterations: Newton iterations of the last call.
        total_iterations: Newton iterations since construction.
        max_iterations: The bound on iterations per call.
    """

    max_iterations = 100

    def __init__(
        self,
        kp: FloatArray,
        kd: FloatArray,
        H: FloatArray,
        phi: FloatArray,
        beta: FloatArray,
        feedforward: bool | FloatArray,
    ) -> None:
        self.dim = kp.size
        self.kp, self.kd, self.H, self.phi, self.beta = kp, kd, H, phi, beta
        self.feedforward = per_axis_flag("feedforward", feedforward, self.dim)
        self._any_feedforward = bool(np.any(self.feedforward))
        self._r_gain = kp - kd * beta
        self._r_zero = not self._any_feedforward and bool(np.all(self._r_gain == 0.0))
        self._layer_slope = kd + H / phi  # df/ds inside the layer
        self._y_edge = kd * phi + H  # f(phi): |y| <= y_edge  <=>  |s| <= phi
        self._y_edge_list = self._y_edge.tolist()
        self._inverse_edge = 1.0 / self._y_edge
        self._piece = np.empty((5, self.dim))
        self._offset_unit = H / kd  # f^-1(y) = y / kd - sign(y) H / kd outside the layer
        self.reset()
        self.iterations = 0
        self.total_iterations = 0

    def axis_parameters(self) -> dict[str, FloatArray]:
        return {
            "r_gain": self._r_gain,
            "feedforward": self.feedforward,
            "beta": self.beta,
            "kd": self.kd,
            "H": self.H,
            "phi": self.phi,
        }

    def scaled(self, factor: float) -> SlidingModeResolver:
        if factor == 1.0:
            return self
        return SlidingModeResolver(self.kp, self.kd, factor * self.H, factor * self.phi, self.beta, self.feedforward)

    def reset(self) -> None:
        """Start again from the piece inside the layer on every axis, the warm start of a
        new run."""
        self._regions: tuple[int, ...] = (0,) * self.dim  # -1, 0, +1 per axis
        self._set_piece(self._regions)

    @property
    def is_pure_sliding(self) -> bool:
        """Whether ``u`` depends on ``e`` only through ``s`` (``r = 0``: ``beta = kp / kd`` and
        no feed-forward), so that ``u = y`` solves ``(P + A) u = beta e + c + o`` on a piece."""
        return self._r_zero

    @property
    def piece(self) -> FloatArray:
        """The current linear piece as a ``(10, m)`` array, for the compiled step.

        Rows: the diagonal of ``P``, the offset ``o`` (so that ``(P + A) y = b + o`` on the
        piece), the region per axis (-1, 0 or +1), ``1 / (kd phi + H)`` (the inverse of the
        layer's edge in ``y``) and ``beta``; then the constants the compiled Newton needs to
        move to another piece: ``kd + H / phi``, ``kd``, ``H``, ``kd phi + H`` and ``phi``.
        The compiled step writes the piece it moves to into rows 0-2, in place; the law
        takes it with :meth:`adopt_piece`.
        """
        return self._piece

    def adopt_piece(self) -> None:
        """Take the piece that the compiled step wrote into :attr:`piece` (rows 0-2), as the
        warm start of the next call."""
        regions = tuple(int(region) for region in self._piece[2])
        if regions != self._regions:
            self._set_piece(regions)

    def _set_piece(self, regions: tuple[int, ...]) -> None:
        """Cache the linear piece ``f^-1(y) = P y - o`` of a region pattern."""
        z = np.array(regions, dtype=float)
        inside = z == 0.0
        self._P = np.diag(np.where(inside, 1.0 / self._layer_slope, 1.0 / self.kd))
        self._o = z * self._offset_unit
        self._o_zero = bool(np.all(inside))
        self._regions = regions
        self._piece = np.ascontiguousarray(
            np.stack(
                [
                    np.diag(self._P), self._o, z, self._inverse_edge, self.beta,
                    self._layer_slope, self.kd, self.H, self._y_edge, self.phi,
                ]
            )
        )  # fmt: skip

    def _classify(self, y: list[float]) -> tuple[int, ...]:
        return tuple(
            0 if -edge <= value <= edge else (1 if value > 0.0 else -1)
            for value, edge in zip(y, self._y_edge_list, strict=True)
        )

    def _inverse_f(self, y: FloatArray) -> FloatArray:
        """``f^-1(y)``, the sliding variable ``s`` of a command ``y``."""
        inside = np.abs(y) <= self._y_edge
        return np.where(inside, y / self._layer_slope, (y - np.sign(y) * self.H) / self.kd)

    def _merit(self, y: FloatArray, A: FloatArray, b: FloatArray) -> float:
        """``Phi(y)``; its gradient is ``f^-1(y) + A y - b``."""
        magnitude = np.abs(y)
        inside = magnitude <= self._y_edge
        edge_value = self._y_edge**2 / (2.0 * self._layer_slope)
        outer = edge_value + ((magnitude - self.H) ** 2 - (self.kd * self.phi) ** 2) / (2.0 * self.kd)
        F = np.where(inside, y * y / (2.0 * self._layer_slope), outer)
        return float(F.sum() + 0.5 * y @ A @ y - b @ y)

    def resolve(self, e: FloatArray, c: FloatArray, A: FloatArray) -> FloatArray:
        if self._r_zero:
            r = None
            b = self.beta * e + c
        else:
            r = self._r_gain * e
            if self._any_feedforward:
                r = r + self.feedforward * c
            b = self.beta * e + c - np.dot(A, r)
        # Newton on the piece guessed from the previous call; accept it if the guess holds.
        y = solve_spd(self._P + A, b if self._o_zero else b + self._o)
        if self._o_zero:
            scaled = (y * self._inverse_edge).tolist()
            holds = max(scaled) <= 1.0 and min(scaled) >= -1.0
        else:
            holds = self._classify(y.tolist()) == self._regions
        if holds:
            self.iterations = 1
            self.total_iterations += 1
        else:
            y, self.iterations = self._globalized(y, A, b)
            self.total_iterations += self.iterations
        return y if r is None else r + y

    def _globalized(self, y: FloatArray, A: FloatArray, b: FloatArray) -> tuple[FloatArray, int]:
        """Newton from ``y`` with Armijo steps on ``Phi``, until a piece's solution holds."""
        sigma = 1e-4
        scale = 1.0 + float(np.abs(b).max())
        for iteration in range(2, self.max_iterations + 2):
            regions = self._classify(y.tolist())
            self._set_piece(regions)
            gradient = self._inverse_f(y) + A @ y - b
            if float(np.abs(gradient).max()) <= 1e-13 * scale:
                return y, iteration
            candidate = solve_spd(self._P + A, b + self._o)
            if self._classify(candidate.tolist()) == regions:
                return candidate, iteration
            direction = candidate - y
            slope = float(gradient @ direction)  # < 0: the piece's Hessian is positive definite
            merit = self._merit(y, A, b)
            step = 1.0
            while step > 1e-12:
                trial = y + step * direction
                if self._merit(trial, A, b) <= merit + sigma * step * slope:
                    break
                step *= 0.5
            y = trial
        residual = float(np.abs(self._inverse_f(y) + A @ y - b).max())
        raise SolverError(
            f"PD+SMC loop solve did not converge in {self.max_iterations} iterations "
            f"(residual {residual:.3g}); this indicates a non-symmetric or indefinite A = J M"
        )

    def residual(self, u: FloatArray, e: FloatArray, c: FloatArray, A: FloatArray) -> float:
        """How far ``u`` is from satisfying eq. (14)-(19) with ``de/dt = c - A u``: the
        largest ``|u - kp e - kd de - H sat(s / phi) (- c)|`` over the axes."""
        de = c - A @ u
        s = self.beta * e + de
        law = self.kp * e + self.kd * de + self.H * saturation(s / self.phi) + self.feedforward * c
        return float(np.abs(u - law).max())


def concatenate(laws: list[BoundLaw]) -> BoundLaw:
    """One law for a level's stacked tasks, axis by axis (see :meth:`BoundLaw.axis_parameters`).

    Rate-free laws combine into a rate-free law, linear ones into a
    :class:`LinearResolver`, and any mix with a sliding law into a
    :class:`SlidingModeResolver` whose linear axes have ``H = 0``: each is the same per-axis
    law, so the level's loop is solved exactly in one go.

    Raises:
        InvalidParameterError: if rate-free and rate-dependent laws share a level (give them
            different priorities).
    """
    if len(laws) == 1:
        return laws[0]
    if any(law.rate_free for law in laws) != all(law.rate_free for law in laws):
        raise InvalidParameterError(
            "a level mixes rate-free laws (a P law with midpoint=False) and laws with a rate term; "
            "give those tasks different priorities"
        )
    parts = [law.axis_parameters() for law in laws]
    joined = {key: np.concatenate([part[key] for part in parts]) for key in parts[0]}
    dim = joined["kd"].size
    if laws[0].rate_free:
        return RateFreeProportional(dim, joined["r_gain"], joined["feedforward"])
    if not np.any(joined["H"]) and not np.any(joined["beta"]):
        return LinearResolver(dim, joined["r_gain"], joined["kd"], joined["feedforward"])
    beta, kd = joined["beta"], joined["kd"]
    return SlidingModeResolver(
        kp=joined["r_gain"] + kd * beta,
        kd=kd,
        H=joined["H"],
        phi=joined["phi"],
        beta=beta,
        feedforward=joined["feedforward"],
    )


def saturation(value: FloatArray) -> FloatArray:
    """The unit saturation of eq. (16): ``value`` clipped to ``[-1, 1]``."""
    return np.clip(value, -1.0, 1.0)


LAWS: dict[str, type[FeedbackLaw]] = {"pd-smc": PDSMCLaw, "pd": PDLaw, "p": ProportionalLaw}
