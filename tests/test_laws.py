"""Feedback laws: gain validation, and the exact solution of each law's algebraic loop.

Every law is resolved against ``de/dt = c - A u`` with ``A = J_x M`` symmetric positive
semi-definite. The PD+SMC resolver must return the unique ``u`` that satisfies eq. (14)-(19)
for any such ``A``, singular ones included.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from feedback_ik import PDLaw, PDSMCLaw, ProportionalLaw
from feedback_ik.exceptions import InvalidParameterError, ShapeMismatchError
from feedback_ik.laws import SlidingModeResolver, per_axis, saturation

DIMENSIONS = (1, 2, 3, 4, 6)


def law_name(law) -> str:
    return type(law).__name__


# -- gains -------------------------------------------------------------------------------------


def test_per_axis_accepts_a_scalar():
    gain = per_axis("kp", 2.5, 3)
    assert gain.dtype == np.float64
    np.testing.assert_array_equal(gain, [2.5, 2.5, 2.5])


def test_per_axis_accepts_a_vector():
    np.testing.assert_array_equal(per_axis("kp", [1, 2, 3], 3), [1.0, 2.0, 3.0])


def test_per_axis_accepts_a_diagonal_matrix():
    np.testing.assert_array_equal(per_axis("kp", 500.0 * np.eye(4), 4), [500.0] * 4)
    np.testing.assert_array_equal(per_axis("kd", np.diag([1.0, 2.0, 3.0]), 3), [1.0, 2.0, 3.0])


def test_per_axis_does_not_alias_its_input():
    value = np.array([1.0, 2.0, 3.0])
    gain = per_axis("kp", value, 3)
    value[0] = 99.0
    assert gain[0] == 1.0


def test_per_axis_rejects_off_diagonal_matrix():
    matrix = np.eye(3)
    matrix[0, 2] = 0.5
    with pytest.raises(ShapeMismatchError, match=r"gain kp must be diagonal.*largest 0\.5"):
        per_axis("kp", matrix, 3)


@pytest.mark.parametrize(
    ("value", "shape_text"),
    [([1.0, 2.0], r"\(2,\)"), (np.ones((3, 4)), r"\(3, 4\)"), (np.ones((1, 3)), r"\(1, 3\)"), (np.ones(4), r"\(4,\)")],
)
def test_per_axis_rejects_wrong_shape(value, shape_text):
    expected = rf"gain kd has shape {shape_text}; expected a scalar, \(3,\) or \(3, 3\)"
    with pytest.raises(ShapeMismatchError, match=expected):
        per_axis("kd", value, 3)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf, [1.0, np.nan, 2.0], np.diag([1.0, np.nan, 1.0])])
def test_per_axis_rejects_non_finite(value):
    with pytest.raises(InvalidParameterError, match="gain H has non-finite values") as excinfo:
        per_axis("H", value, 3)
    assert type(excinfo.value) is InvalidParameterError


@pytest.mark.parametrize("value", [-1.0, [1.0, -0.1, 2.0], -np.eye(3)])
def test_per_axis_rejects_negative(value):
    with pytest.raises(InvalidParameterError, match="gain kp must be >= 0") as excinfo:
        per_axis("kp", value, 3)
    assert type(excinfo.value) is InvalidParameterError


def test_per_axis_strict_rejects_zero():
    assert per_axis("kp", 0.0, 2).tolist() == [0.0, 0.0]
    with pytest.raises(InvalidParameterError, match="gain phi must be > 0"):
        per_axis("phi", [0.01, 0.0], 2, strict=True)


@pytest.mark.parametrize("dt", [None, 1e-3])
def test_pdsmc_rejects_zero_kd(dt):
    with pytest.raises(InvalidParameterError, match="gain kd must be > 0"):
        PDSMCLaw(kd=0.0).bind(4, dt)


@pytest.mark.parametrize(
    ("law", "message"),
    [
        (PDSMCLaw(phi=0.0), "gain phi must be > 0"),
        (PDSMCLaw(kp=-1.0), "gain kp must be >= 0"),
        (PDSMCLaw(H=np.nan), "gain H has non-finite"),
        (PDSMCLaw(beta=-2.0), "gain beta must be >= 0"),
        (PDLaw(kd=-1.0), "gain kd must be >= 0"),
        (ProportionalLaw(kp=np.inf), "gain kp has non-finite"),
    ],
)
def test_laws_reject_invalid_gains(law, message):
    with pytest.raises(InvalidParameterError, match=message):
        law.bind(4)


@pytest.mark.parametrize("law", [PDSMCLaw(kp=[1.0, 2.0]), PDLaw(kd=np.ones((4, 3))), ProportionalLaw(kp=np.ones(5))])
def test_laws_reject_gains_of_the_wrong_shape(law):
    with pytest.raises(ShapeMismatchError):
        law.bind(4)


def test_pdsmc_accepts_the_papers_matrix_gains():
    law = PDSMCLaw(kp=500.0 * np.eye(4), kd=10.0 * np.eye(4), H=500.0 * np.eye(4))
    assert isinstance(law.bind(4), SlidingModeResolver)
    assert isinstance(law.bind(4, dt=1e-3), SlidingModeResolver)


# -- the PD+SMC loop ---------------------------------------------------------------------------


def tolerance(
    resolver: SlidingModeResolver,
    u: np.ndarray,
    A: np.ndarray,
    e: np.ndarray | None = None,
    c: np.ndarray | None = None,
) -> float:
    """The round-off floor of the loop solve, in the law's own residual.

    The solver works on ``f^-1(y) + A y = b`` with ``b = beta e + c - A r``; a backward-
    stable solve leaves a residual there of a few ``eps (|b| + ||A|| |u| + |u|)``, and
    ``residual()`` measures it through the law's slope ``kd + H / phi``, up to 5e4 at the
    paper's gains. So the floor is ``eps * (kd + H / phi) * (|b| + ||A|| |u| + |u|)``, with a
    safety factor of 1024 (Cholesky and the residual itself each round at about m^2 eps)
    and an absolute 1e-12.
    """
    slope = float(np.max(resolver.kd + resolver.H / resolver.phi))
    norm_u = float(np.linalg.norm(u))
    norm_a = float(np.linalg.norm(A, 2))
    norm_b = 0.0
    if e is not None and c is not None:
        norm_b = float(np.linalg.norm(resolver.beta * e + c)) + norm_a * float(np.linalg.norm(resolver.kp * e + c))
    return 1e-12 + 1024.0 * np.finfo(float).eps * slope * (norm_b + norm_a * norm_u + norm_u)


def random_psd(rng: np.random.Generator, m: int) -> np.ndarray:
    """``scale * J J^T`` with ``J`` of random rank ``0..m`` and scale in ``[1e-8, 1e4]``."""
    rank = int(rng.integers(0, m + 1))
    jacobian = rng.normal(size=(m, rank)) if rank else np.zeros((m, 1))
    return 10.0 ** rng.uniform(-8.0, 4.0) * (jacobian @ jacobian.T)


def random_vector(rng: np.random.Generator, m: int) -> np.ndarray:
    """A vector of log-uniform size between 1e-7 and 10: inside and outside the layer."""
    return rng.normal(size=m) * 10.0 ** rng.uniform(-7.0, 1.0)


def sliding_variable(resolver: SlidingModeResolver, u, e, c, A) -> np.ndarray:
    return resolver.beta * e + c - A @ u


@pytest.mark.parametrize("m", DIMENSIONS)
def test_pdsmc_solves_the_loop_exactly(m, rng):
    resolver = PDSMCLaw().bind(m)
    assert isinstance(resolver, SlidingModeResolver)
    inside = outside = 0
    for _ in range(400):
        A, e, c = random_psd(rng, m), random_vector(rng, m), random_vector(rng, m)
        u = resolver.resolve(e, c, A)
        assert u.shape == (m,)
        assert resolver.residual(u, e, c, A) <= tolerance(resolver, u, A, e, c)
        layer = np.abs(sliding_variable(resolver, u, e, c, A)) <= resolver.phi
        inside += int(layer.sum())
        outside += int((~layer).sum())
    # The samples exercise both sides of the boundary layer.
    assert inside > 50 * m
    assert outside > 50 * m


@pytest.mark.parametrize("m", DIMENSIONS)
def test_pdsmc_solves_the_loop_on_well_scaled_problems_to_1e_9(m, rng):
    """Where conditioning allows (||A|| <= 0.2 at the paper's gains): the plain criterion."""
    resolver = PDSMCLaw().bind(m)
    for _ in range(200):
        A = random_psd(rng, m)
        A *= 0.2 / max(float(np.linalg.norm(A, 2)), 0.2)
        e, c = random_vector(rng, m), random_vector(rng, m)
        u = resolver.resolve(e, c, A)
        assert resolver.residual(u, e, c, A) <= 1e-9 * (1.0 + float(np.linalg.norm(u)))


@pytest.mark.parametrize("m", DIMENSIONS)
def test_discrete_pdsmc_solves_its_bound_loop_exactly(m, rng):
    resolver = PDSMCLaw().bind(m, dt=1e-3)
    for _ in range(300):
        A, e, c = random_psd(rng, m), random_vector(rng, m), random_vector(rng, m)
        u = resolver.resolve(e, c, A)
        assert resolver.residual(u, e, c, A) <= tolerance(resolver, u, A, e, c)


@pytest.mark.parametrize("dt", [1e-4, 1e-3, 1e-2])
def test_discrete_pdsmc_is_the_continuous_law_at_the_midpoint_error(dt, rng):
    """bind(m, dt) is the continuous law evaluated at e + (dt / 2) de/dt (module docstring)."""
    m = 4
    law = PDSMCLaw()
    continuous, discrete = law.bind(m), law.bind(m, dt=dt)
    for _ in range(200):
        A, e, c = random_psd(rng, m), random_vector(rng, m), random_vector(rng, m)
        u = discrete.resolve(e, c, A)
        midpoint = e + 0.5 * dt * (c - A @ u)
        assert continuous.residual(u, midpoint, c, A) <= tolerance(continuous, u, A)


def test_pdsmc_on_real_robot_jacobians(scara, panda, rng):
    """A = J J^T of the SCARA (position + yaw) and the Panda (position), at random postures."""
    import pinocchio as pin

    for robot, rows in ((scara, [0, 1, 2, 5]), (panda, [0, 1, 2])):
        resolver = PDSMCLaw().bind(len(rows))
        frame_id = robot.frame_id(robot.end_effector)
        for _ in range(50):
            q = robot.random_configuration(rng)
            J = pin.computeFrameJacobian(robot.model, robot.data, q, frame_id, pin.LOCAL_WORLD_ALIGNED)[rows]
            A = J @ J.T
            e, c = random_vector(rng, len(rows)), random_vector(rng, len(rows))
            u = resolver.resolve(e, c, A)
            assert resolver.residual(u, e, c, A) <= tolerance(resolver, u, A, e, c)


def bisect_axis(a: float, e: float, c: float, gains: dict[str, float]) -> float:
    """The loop of one decoupled axis, ``u = law(e, c - a u)``, solved by bisection on ``u``."""
    kp, kd, H, phi, beta = (gains[key] for key in ("kp", "kd", "H", "phi", "beta"))

    def gap(u: float) -> float:  # strictly increasing in u
        de = c - a * u
        return u - (kp * e + kd * de + H * min(1.0, max(-1.0, (beta * e + de) / phi)))

    low, high = -1e6, 1e6
    for _ in range(200):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if gap(middle) < 0.0 else (low, middle)
    return 0.5 * (low + high)


def test_pdsmc_decoupled_loop_matches_bisection(rng):
    """With a diagonal A the axes decouple into monotone scalar equations: an independent solver."""
    m = 3
    gains = {"kp": 500.0, "kd": 10.0, "H": 500.0, "phi": 0.01, "beta": 50.0}
    resolver = PDSMCLaw().bind(m)
    for _ in range(100):
        a = 10.0 ** rng.uniform(-4.0, 2.0, size=m)
        e, c = random_vector(rng, m), random_vector(rng, m)
        u = resolver.resolve(e, c, np.diag(a))
        expected = [bisect_axis(a[i], e[i], c[i], gains) for i in range(m)]
        np.testing.assert_allclose(u, expected, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("law", [PDSMCLaw(), PDLaw(), PDLaw(kd=0.0), ProportionalLaw()], ids=law_name)
@pytest.mark.parametrize("dt", [None, 1e-3])
@pytest.mark.parametrize("m", DIMENSIONS)
def test_resolve_returns_one_command_per_task_axis(law, dt, m, rng):
    u = law.bind(m, dt).resolve(random_vector(rng, m), random_vector(rng, m), random_psd(rng, m))
    assert isinstance(u, np.ndarray)
    assert u.shape == (m,)
    assert np.all(np.isfinite(u))


def test_pdsmc_answer_does_not_depend_on_the_previous_call(rng):
    """The resolver warm-starts from its last call; the answer must not depend on it."""
    m = 4
    resolver = PDSMCLaw().bind(m)
    A, e, c = random_psd(rng, m), random_vector(rng, m), random_vector(rng, m)
    first = resolver.resolve(e, c, A).copy()
    for _ in range(20):
        resolver.resolve(random_vector(rng, m) * 1e3, random_vector(rng, m), random_psd(rng, m))
    np.testing.assert_allclose(resolver.resolve(e, c, A), first, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(PDSMCLaw().bind(m).resolve(e, c, A), first, rtol=1e-10, atol=1e-12)


def test_pdsmc_with_zero_loop_gain_is_the_open_loop_law(rng):
    """With A = 0, de/dt = c: u is the law evaluated directly."""
    m = 3
    resolver = PDSMCLaw().bind(m)
    for _ in range(50):
        e, c = random_vector(rng, m), random_vector(rng, m)
        u = resolver.resolve(e, c, np.zeros((m, m)))
        expected = 500.0 * e + 10.0 * c + 500.0 * saturation((50.0 * e + c) / 0.01)
        np.testing.assert_allclose(u, expected, rtol=1e-12, atol=1e-12)


def test_pdsmc_with_feedforward_solves_its_loop(rng):
    m = 4
    resolver = PDSMCLaw(feedforward=True, beta=[10.0, 20.0, 30.0, 40.0]).bind(m)
    for _ in range(200):
        A, e, c = random_psd(rng, m), random_vector(rng, m), random_vector(rng, m)
        u = resolver.resolve(e, c, A)
        assert resolver.residual(u, e, c, A) <= tolerance(resolver, u, A, e, c)


@pytest.mark.parametrize(
    "law", [PDSMCLaw(), PDSMCLaw(feedforward=True), PDLaw(), PDLaw(kd=0.0), ProportionalLaw()], ids=law_name
)
@pytest.mark.parametrize("dt", [None, 1e-3])
def test_satisfied_law_gives_zero_command(law, dt, rng):
    m = 4
    bound = law.bind(m, dt)
    for _ in range(10):
        u = bound.resolve(np.zeros(m), np.zeros(m), random_psd(rng, m))
        np.testing.assert_allclose(u, 0.0, atol=1e-15)


# -- hypothesis: the PD+SMC loop for any gains and any PSD A -----------------------------------


def finite(low: float, high: float) -> st.SearchStrategy[float]:
    return st.floats(low, high, allow_nan=False, allow_infinity=False)


@st.composite
def loop_problems(draw):
    # m = 1 is covered by the parametrized tests above; here the larger loops are searched.
    m = draw(st.integers(2, 6))
    rank = draw(st.integers(0, m))
    jacobian = draw(hnp.arrays(np.float64, (m, max(rank, 1)), elements=finite(-10.0, 10.0)))
    if rank == 0:
        jacobian[:] = 0.0
    A = 10.0 ** draw(finite(-8.0, 3.0)) * (jacobian @ jacobian.T)
    e = draw(hnp.arrays(np.float64, m, elements=finite(-1.0, 1.0))) * 10.0 ** draw(finite(-7.0, 1.0))
    c = draw(hnp.arrays(np.float64, m, elements=finite(-1.0, 1.0))) * 10.0 ** draw(finite(-7.0, 1.0))
    gains = {
        "kp": draw(hnp.arrays(np.float64, m, elements=finite(0.0, 1000.0))),
        "kd": draw(hnp.arrays(np.float64, m, elements=finite(0.01, 100.0))),
        "H": draw(hnp.arrays(np.float64, m, elements=finite(0.0, 1000.0))),
        "phi": draw(hnp.arrays(np.float64, m, elements=finite(1e-4, 1.0))),
        "beta": draw(st.none() | hnp.arrays(np.float64, m, elements=finite(0.0, 500.0))),
        "feedforward": draw(st.booleans()),
    }
    dt = draw(st.none() | finite(1e-4, 5e-2))
    return PDSMCLaw(**gains), dt, A, e, c


@settings(max_examples=300, derandomize=True, deadline=None, database=None)
@given(loop_problems())
def test_pdsmc_loop_property(problem):
    law, dt, A, e, c = problem
    resolver = law.bind(e.size, dt)
    u = resolver.resolve(e, c, A)
    assert np.all(np.isfinite(u))
    assert resolver.residual(u, e, c, A) <= tolerance(resolver, u, A, e, c)


@settings(max_examples=100, derandomize=True, deadline=None, database=None)
@given(loop_problems())
def test_pdsmc_loop_property_continuous_paper_gains(problem):
    _, _, A, e, c = problem
    resolver = PDSMCLaw().bind(e.size)
    u = resolver.resolve(e, c, A)
    assert resolver.residual(u, e, c, A) <= tolerance(resolver, u, A, e, c)


# -- PD and P laws -----------------------------------------------------------------------------


def linear_tolerance(u: np.ndarray, A: np.ndarray, kd: float) -> float:
    return 1e-10 * (1.0 + float(np.linalg.norm(u))) * (1.0 + kd * float(np.linalg.norm(A, 2)))


@pytest.mark.parametrize("feedforward", [True, False])
@pytest.mark.parametrize(("kp", "kd"), [(100.0, 1.0), (50.0, 0.0), ([1.0, 20.0, 300.0, 4.0], [0.5, 0.0, 2.0, 10.0])])
def test_pd_law_solves_its_loop(kp, kd, feedforward, rng):
    m = 4
    bound = PDLaw(kp=kp, kd=kd, feedforward=feedforward).bind(m)
    kp_axes, kd_axes = per_axis("kp", kp, m), per_axis("kd", kd, m)
    for _ in range(100):
        A, e, c = random_psd(rng, m), random_vector(rng, m), random_vector(rng, m)
        u = bound.resolve(e, c, A)
        law = kp_axes * e + kd_axes * (c - A @ u) + (c if feedforward else 0.0)
        np.testing.assert_allclose(u, law, rtol=0.0, atol=linear_tolerance(u, A, float(kd_axes.max())))


@pytest.mark.parametrize("feedforward", [True, False])
def test_discrete_pd_law_is_the_law_at_the_midpoint_error(feedforward, rng):
    m, dt, kp, kd = 3, 1e-2, 100.0, 1.0
    bound = PDLaw(kp=kp, kd=kd, feedforward=feedforward).bind(m, dt=dt)
    for _ in range(100):
        A, e, c = random_psd(rng, m), random_vector(rng, m), random_vector(rng, m)
        u = bound.resolve(e, c, A)
        de = c - A @ u
        law = kp * (e + 0.5 * dt * de) + kd * de + (c if feedforward else 0.0)
        np.testing.assert_allclose(u, law, rtol=0.0, atol=linear_tolerance(u, A, kd + kp * dt))


@pytest.mark.parametrize("feedforward", [True, False])
def test_proportional_law(feedforward, rng):
    m = 4
    kp = np.array([1.0, 10.0, 100.0, 1000.0])
    bound = ProportionalLaw(kp=kp, feedforward=feedforward).bind(m)
    for _ in range(50):
        A, e, c = random_psd(rng, m), random_vector(rng, m), random_vector(rng, m)
        np.testing.assert_allclose(bound.resolve(e, c, A), kp * e + (c if feedforward else 0.0), rtol=1e-15)


@pytest.mark.parametrize("feedforward", [True, False])
def test_discrete_proportional_law_is_the_law_at_the_midpoint_error(feedforward, rng):
    m, dt, kp = 4, 1e-2, 100.0
    bound = ProportionalLaw(kp=kp, feedforward=feedforward).bind(m, dt=dt)
    for _ in range(100):
        A, e, c = random_psd(rng, m), random_vector(rng, m), random_vector(rng, m)
        u = bound.resolve(e, c, A)
        law = kp * (e + 0.5 * dt * (c - A @ u)) + (c if feedforward else 0.0)
        np.testing.assert_allclose(u, law, rtol=0.0, atol=linear_tolerance(u, A, kp * dt))


def test_law_names():
    assert PDSMCLaw().name == "pd-smc"
    assert PDLaw().name == "pd"
    assert ProportionalLaw().name == "p"


def test_saturation():
    values = np.array([-5.0, -1.0, -0.25, 0.0, 0.5, 1.0, 3.0])
    np.testing.assert_array_equal(saturation(values), [-1.0, -1.0, -0.25, 0.0, 0.5, 1.0, 1.0])


@pytest.mark.parametrize("m", DIMENSIONS)
def test_the_compiled_newton_is_the_numpy_one(m, rng):
    """:func:`feedback_ik._compiled.sliding_newton`, from the current piece's solution that
    left it, against its numpy oracle ``SlidingModeResolver._globalized``: the same solution
    (to the solve's round-off floor), the same iteration count and the same piece, written
    into the piece table as ``_set_piece`` writes it."""
    pytest.importorskip("numba", reason="the compiled Newton needs numba (the 'fast' extra)")
    from feedback_ik import _compiled as compiled

    resolver = PDSMCLaw().bind(m, dt=1e-3)
    assert resolver.is_pure_sliding
    changed = 0
    for _ in range(400):
        A, e, c = random_psd(rng, m), random_vector(rng, m), random_vector(rng, m)
        resolver.reset()
        b = resolver.beta * e + c
        y = np.linalg.solve(np.diag(resolver.piece[0]) + A, b + resolver.piece[1])
        if np.all(np.abs(y) * resolver.piece[3] <= 1.0):
            continue  # the piece holds: no Newton
        changed += 1
        table = resolver.piece.copy()
        y_compiled = y.copy()
        iterations = compiled.sliding_newton(A, b, y_compiled, table, np.empty((m, m)), np.empty((3, m)))
        y_numpy, expected = resolver._globalized(y.copy(), A, b)
        assert iterations == expected
        scale = tolerance(resolver, y_numpy, A)
        np.testing.assert_allclose(y_compiled, y_numpy, rtol=0.0, atol=scale)
        resolver._set_piece(resolver._classify(y_numpy.tolist()))
        np.testing.assert_array_equal(table, resolver.piece)
    assert changed > 100  # the samples leave the layer's piece often
