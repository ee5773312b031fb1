"""Properties of :class:`rfel_pin.Robot`: dynamics, regressors and input checks.

Every registry robot plus the fixtures of ``tests/data`` (prismatic, continuous and fixed
joints, ``nq != nv``, friction) is checked at seeded random states.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator

import numpy as np
import pinocchio as pin
import pytest

from rfel_pin import Robot, list_robots
from rfel_pin.exceptions import FrameNotFound, InvalidInput, NonFiniteInput, RfelError, ShapeError
from rfel_pin.friction import COULOMB_SMOOTHING, smooth_sign

ROBOTS = [*list_robots(), "mixed_joints.urdf", "friction_joints.urdf"]
N_STATES = 20
TOL = 1e-9

State = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def states(robot: Robot, seed: int = 0, n: int = N_STATES) -> Iterator[State]:
    """``n`` seeded random ``(q, v, a, v_r, a_r)``, ``q`` from ``robot.random_configuration``."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = robot.random_configuration(rng)
        v, a, v_r, a_r = rng.normal(size=(4, robot.nv))
        yield q, v, a, v_r, a_r


@pytest.fixture(params=ROBOTS)
def robot(request: pytest.FixtureRequest, cached_robot: Callable[[str], Robot]) -> Robot:
    return cached_robot(request.param)


# ---------------------------------------------------------------------------- sizes, states
def test_sizes_are_consistent(robot: Robot) -> None:
    """Vector sizes, parameter count and names agree with the Pinocchio model."""
    assert robot.nq == robot.model.nq and robot.nv == robot.model.nv
    assert robot.neutral().shape == (robot.nq,)
    assert robot.parameters().shape == (10 * robot.n_bodies,)
    assert len(robot.parameter_names()) == 10 * robot.n_bodies
    assert len(robot.parameter_names(friction=True)) == 10 * robot.n_bodies + 2 * robot.nv
    assert len(set(robot.parameter_names(friction=True))) == 10 * robot.n_bodies + 2 * robot.nv
    assert len(robot.joint_names) == robot.n_bodies
    assert robot.ee_frame in robot.frame_names


def test_random_configuration_is_seeded_and_valid(robot: Robot) -> None:
    """Same seed gives the same q; q lies within limits and continuous joints stay unit."""
    q1 = robot.random_configuration(np.random.default_rng(7))
    q2 = robot.random_configuration(np.random.default_rng(7))
    np.testing.assert_array_equal(q1, q2)
    for q, *_ in states(robot):
        assert np.all(q >= robot.lower_limit - 1e-12) and np.all(q <= robot.upper_limit + 1e-12)
        for j in range(1, robot.model.njoints):
            joint = robot.model.joints[j]
            if joint.nq == 2 and joint.nv == 1:  # continuous: (cos, sin)
                c, s = q[joint.idx_q : joint.idx_q + 2]
                assert abs(c * c + s * s - 1.0) < 1e-12


def test_integrate_difference_roundtrip(robot: Robot) -> None:
    """``difference(q, integrate(q, dq)) == dq`` for small tangent steps."""
    rng = np.random.default_rng(1)
    for q, *_ in states(robot, n=5):
        dq = 0.3 * rng.normal(size=robot.nv)
        np.testing.assert_allclose(robot.difference(q, robot.integrate(q, dq)), dq, atol=1e-12)


# ---------------------------------------------------------------------------- dynamics
def test_mass_matrix_symmetric_and_equals_rnea_columns(robot: Robot) -> None:
    """M(q) is symmetric, positive definite, and its columns are rnea(q, 0, e_i) - g(q)."""
    zero = np.zeros(robot.nv)
    for q, *_ in states(robot, n=5):
        m = robot.mass_matrix(q)
        g = robot.gravity(q)
        np.testing.assert_array_equal(m, m.T)
        assert np.linalg.eigvalsh(m).min() > 0
        for i, e in enumerate(np.eye(robot.nv)):
            np.testing.assert_allclose(m[:, i], robot.rnea(q, zero, e) - g, rtol=0, atol=TOL)


def test_rnea_equals_m_c_g(robot: Robot) -> None:
    """rnea(q, v, a) == M a + C(q, v) v + g(q)."""
    for q, v, a, _, _ in states(robot):
        expected = robot.mass_matrix(q) @ a + robot.coriolis_matrix(q, v) @ v + robot.gravity(q)
        np.testing.assert_allclose(robot.rnea(q, v, a), expected, rtol=0, atol=TOL)


def test_regressor_times_parameters_is_rnea(robot: Robot) -> None:
    """|regressor(q, v, a) @ parameters() - rnea(q, v, a)| < 1e-9."""
    pi = robot.parameters()
    for q, v, a, _, _ in states(robot):
        y = robot.regressor(q, v, a)
        assert y.shape == (robot.nv, 10 * robot.n_bodies)
        np.testing.assert_allclose(y @ pi, robot.rnea(q, v, a), rtol=0, atol=TOL)


def test_slotine_li_regressor_is_exact(robot: Robot) -> None:
    """|Y_SL(q, v, v_r, a_r) @ pi - (M a_r + C(q, v) v_r + g)| < 1e-9."""
    pi = robot.parameters()
    for q, v, _, v_r, a_r in states(robot):
        y = robot.slotine_li_regressor(q, v, v_r, a_r)
        assert y.shape == (robot.nv, 10 * robot.n_bodies)
        expected = robot.mass_matrix(q) @ a_r + robot.coriolis_matrix(q, v) @ v_r + robot.gravity(q)
        np.testing.assert_allclose(y @ pi, expected, rtol=0, atol=TOL)


def test_slotine_li_with_v_r_equal_v_is_classic(robot: Robot) -> None:
    """Y_SL(q, v, v, a) equals the classic regressor Y(q, v, a) column by column."""
    for q, v, a, _, _ in states(robot, n=5):
        np.testing.assert_allclose(
            robot.slotine_li_regressor(q, v, v, a), robot.regressor(q, v, a), rtol=0, atol=TOL
        )


def test_coriolis_is_symmetric_bilinear(robot: Robot) -> None:
    """C(q, v) w == C(q, w) v (Christoffel form) and C(q, v) v == rnea(q, v, 0) - g(q)."""
    zero = np.zeros(robot.nv)
    for q, v, _, w, _ in states(robot):
        np.testing.assert_allclose(
            robot.coriolis_matrix(q, v) @ w, robot.coriolis_matrix(q, w) @ v, rtol=0, atol=TOL
        )
        np.testing.assert_allclose(
            robot.coriolis_matrix(q, v) @ v,
            robot.rnea(q, v, zero) - robot.gravity(q),
            rtol=0,
            atol=TOL,
        )


def test_mdot_minus_2c_is_skew_symmetric(robot: Robot) -> None:
    """Mdot - 2C(q, v) is skew-symmetric, Mdot by central differences along integrate(q, v t)."""
    h = 1e-5
    for q, v, *_ in states(robot):
        m_plus = robot.mass_matrix(robot.integrate(q, h * v))
        m_minus = robot.mass_matrix(robot.integrate(q, -h * v))
        m_dot = (m_plus - m_minus) / (2 * h)
        c = robot.coriolis_matrix(q, v)
        n = m_dot - 2 * c
        scale = np.abs(m_dot).max() + 2 * np.abs(c).max() + 1e-12
        assert np.abs(n + n.T).max() <= 1e-5 * scale
        # equivalently Mdot == C + C^T, which fixes the symmetric part of C too
        assert np.abs(m_dot - c - c.T).max() <= 1e-5 * scale


def test_aba_inverts_rnea(robot: Robot) -> None:
    """aba(q, v, rnea(q, v, a)) == a: forward and inverse dynamics agree."""
    for q, v, a, _, _ in states(robot, n=5):
        np.testing.assert_allclose(robot.aba(q, v, robot.rnea(q, v, a)), a, rtol=1e-8, atol=1e-8)


# ---------------------------------------------------------------------------- kinematics
def test_ee_jacobian_and_jdot_qdot_by_finite_differences(robot: Robot) -> None:
    """Linear J v and Jdot v match central differences of ee_position along integrate(q, v t)."""
    h = 1e-4
    for q, v, *_ in states(robot, n=5):
        x0 = robot.ee_position(q)
        x_plus = robot.ee_position(robot.integrate(q, h * v))
        x_minus = robot.ee_position(robot.integrate(q, -h * v))
        velocity = (x_plus - x_minus) / (2 * h)
        acceleration = (x_plus - 2 * x0 + x_minus) / h**2  # a = 0 along this curve
        np.testing.assert_allclose(robot.ee_jacobian(q)[:3] @ v, velocity, atol=1e-6)
        np.testing.assert_allclose(robot.ee_jdot_qdot(q, v)[:3], acceleration, atol=1e-4)


def test_twolink_conventions(cached_robot: Callable[[str], Robot]) -> None:
    """twolink: tip = (cos q1 + cos(q1+q2), 0, sin q1 + sin(q1+q2)), g(q) of docs/math.md §7,
    M(0)."""
    robot = cached_robot("twolink")
    for q, *_ in states(robot, n=5):
        c1, s1 = np.cos(q[0]), np.sin(q[0])
        c12, s12 = np.cos(q[0] + q[1]), np.sin(q[0] + q[1])
        np.testing.assert_allclose(robot.ee_position(q), [c1 + c12, 0.0, s1 + s12], atol=1e-12)
        gravity = [2 * 9.81 * c1 + 9.81 * c12, 9.81 * c12]
        np.testing.assert_allclose(robot.gravity(q), gravity, atol=1e-12)
    # point masses m1 = m2 = 1 kg at l1 = l2 = 1 m, plus the 1e-7 kg m^2 rotational inertia
    np.testing.assert_allclose(robot.mass_matrix(np.zeros(2)), [[5, 2], [2, 1]], atol=1e-6)


def test_slotine_li_follows_in_place_gravity_change() -> None:
    """After robot.model.gravity is changed in place, Y_SL @ pi uses the new gravity."""
    import pinocchio as pin

    from rfel_pin import load_robot

    robot = load_robot("twolink")
    robot.model.gravity = pin.Motion(np.array([0.0, 0.0, -1.62, 0.0, 0.0, 0.0]))  # the Moon
    for q, v, _, v_r, a_r in states(robot, n=3):
        expected = robot.mass_matrix(q) @ a_r + robot.coriolis_matrix(q, v) @ v_r + robot.gravity(q)
        y = robot.slotine_li_regressor(q, v, v_r, a_r)
        np.testing.assert_allclose(y @ robot.parameters(), expected, rtol=0, atol=TOL)
    np.testing.assert_allclose(robot.gravity(np.zeros(2)), [3 * 1.62, 1.62], atol=1e-12)


# ---------------------------------------------------------------------------- derived robots
def test_with_parameters_roundtrip_and_scaling(cached_robot: Callable[[str], Robot]) -> None:
    """with_parameters(pi) reproduces rnea; doubling pi doubles it; mass <= 0 is refused."""
    robot = cached_robot("ur5")
    pi = robot.parameters()
    same, double = robot.with_parameters(pi), robot.with_parameters(2 * pi, name="heavy")
    assert double.name == "heavy" and robot.name == "ur5"
    for q, v, a, _, _ in states(robot, n=3):
        np.testing.assert_allclose(same.rnea(q, v, a), robot.rnea(q, v, a), atol=TOL)
        np.testing.assert_allclose(double.rnea(q, v, a), 2 * robot.rnea(q, v, a), atol=TOL)
    bad = pi.copy()
    bad[10] = 0.0
    with pytest.raises(InvalidInput, match="body 2 must have a positive mass"):
        robot.with_parameters(bad)
    np.testing.assert_array_equal(robot.parameters(), pi)  # the original is untouched


def test_with_payload_adds_gravity_torque(cached_robot: Callable[[str], Robot]) -> None:
    """A payload m at the ee adds J^T (0, 0, m g) to g(q) and leaves the original untouched."""
    robot = cached_robot("panda")
    mass = 1.5
    loaded = robot.with_payload(mass)
    for q, *_ in states(robot, n=3):
        jac = robot.ee_jacobian(q)[:3]
        extra = jac.T @ np.array([0.0, 0.0, 9.81 * mass])
        np.testing.assert_allclose(loaded.gravity(q) - robot.gravity(q), extra, atol=1e-9)
    assert robot.with_payload(0.0).parameters() @ np.ones(10 * robot.n_bodies) == pytest.approx(
        robot.parameters() @ np.ones(10 * robot.n_bodies)
    )


# ---------------------------------------------------------------------------- friction
def test_friction_fixture_has_friction(cached_robot: Callable[[str], Robot]) -> None:
    """The URDF fixture's <dynamics damping friction> reach the model (non-trivial test)."""
    robot = cached_robot("friction_joints.urdf")
    np.testing.assert_array_equal(robot.model.damping, [0.7, 4.0, 0.05])
    np.testing.assert_array_equal(robot.model.friction, [1.3, 2.5, 0.3])
    assert robot.parameter_names(friction=True)[-2 * robot.nv :] == [
        "shoulder.Fv",
        "extend.Fv",
        "spin.Fv",
        "shoulder.Fc",
        "extend.Fc",
        "spin.Fc",
    ]


def test_friction_columns_of_regressors(robot: Robot) -> None:
    """Y(friction=True) @ pi(friction=True) == rnea + Fv v + Fc tanh(v / 0.01), also Y_SL with
    friction_velocity="measured"; its default evaluates the friction at v_r."""
    pi = robot.parameters(friction=True)
    fv, fc = robot.model.damping, robot.model.friction
    n_rb = 10 * robot.n_bodies
    for q, v, a, v_r, a_r in states(robot):
        v = 0.02 * v  # keep some velocities inside the tanh smoothing band
        friction = fv * v + fc * np.tanh(v / 0.01)
        y = robot.regressor(q, v, a, friction=True)
        assert y.shape == (robot.nv, n_rb + 2 * robot.nv)
        np.testing.assert_allclose(y @ pi, robot.rnea(q, v, a) + friction, rtol=0, atol=TOL)
        y_sl = robot.slotine_li_regressor(
            q, v, v_r, a_r, friction=True, friction_velocity="measured"
        )
        expected = (
            robot.mass_matrix(q) @ a_r
            + robot.coriolis_matrix(q, v) @ v_r
            + robot.gravity(q)
            + friction
        )
        np.testing.assert_allclose(y_sl @ pi, expected, rtol=0, atol=TOL)
        np.testing.assert_array_equal(y_sl[:, n_rb:], robot.friction_regressor(v))
        # the default evaluates the friction columns at the reference velocity, as the basis
        y_ref = robot.slotine_li_regressor(q, v, v_r, a_r, friction=True)
        np.testing.assert_array_equal(y_ref[:, :n_rb], y_sl[:, :n_rb])
        np.testing.assert_array_equal(y_ref[:, n_rb:], robot.friction_regressor(v_r))


def test_friction_regressor_structure(cached_robot: Callable[[str], Robot]) -> None:
    """friction_regressor(v) is [diag(v), diag(tanh(v / v_eps))] with the default v_eps."""
    v = np.array([-0.3, 0.0, 0.004, 2.0])
    y = cached_robot("mixed_joints.urdf").friction_regressor(v)
    np.testing.assert_array_equal(y, np.hstack([np.diag(v), np.diag(np.tanh(v / 0.01))]))
    np.testing.assert_array_equal(smooth_sign(v), np.tanh(v / COULOMB_SMOOTHING))


def test_wraps_a_model_built_in_code() -> None:
    """Robot(model) works on a Pinocchio model built without URDF; a bad ee_frame is refused."""
    model = pin.buildSampleModelManipulator()
    robot = Robot(model, ee_frame="effector_body", name="sample")
    assert robot.visual_model is None and robot.nv == 6
    for q, v, _, v_r, a_r in states(robot, n=3):
        expected = robot.mass_matrix(q) @ a_r + robot.coriolis_matrix(q, v) @ v_r + robot.gravity(q)
        y = robot.slotine_li_regressor(q, v, v_r, a_r)
        np.testing.assert_allclose(y @ robot.parameters(), expected, rtol=0, atol=TOL)
    with pytest.raises(FrameNotFound, match="unknown frame 'nope'.*effector_body"):
        Robot(model, ee_frame="nope")


# ---------------------------------------------------------------------------- results and inputs
def test_public_methods_return_fresh_arrays(cached_robot: Callable[[str], Robot]) -> None:
    """Results of two calls never share memory, so a caller may keep them."""
    robot = cached_robot("panda")
    (q1, v1, a1, vr1, ar1), (q2, v2, a2, vr2, ar2) = list(states(robot, n=2))
    calls: list[tuple[Callable[..., np.ndarray], tuple[np.ndarray, ...], tuple[np.ndarray, ...]]]
    calls = [
        (robot.regressor, (q1, v1, a1), (q2, v2, a2)),
        (robot.slotine_li_regressor, (q1, v1, vr1, ar1), (q2, v2, vr2, ar2)),
        (robot.mass_matrix, (q1,), (q2,)),
        (robot.coriolis_matrix, (q1, v1), (q2, v2)),
        (robot.gravity, (q1,), (q2,)),
        (robot.rnea, (q1, v1, a1), (q2, v2, a2)),
    ]
    for method, args1, args2 in calls:
        first = method(*args1)
        kept = first.copy()
        second = method(*args2)
        assert not np.shares_memory(first, second), method.__name__
        np.testing.assert_array_equal(first, kept)


def test_accepts_lists_ints_float32_and_strided_views(
    cached_robot: Callable[[str], Robot],
) -> None:
    """Array-likes are converted: lists, float32, non-contiguous views give the same result."""
    robot = cached_robot("ur5")
    q, v, a, v_r, a_r = next(states(robot))
    expected = robot.slotine_li_regressor(q, v, v_r, a_r)
    wide = np.zeros((robot.nq, 3))
    wide[:, 1] = q
    np.testing.assert_array_equal(robot.slotine_li_regressor(wide[:, 1], v, v_r, a_r), expected)
    np.testing.assert_array_equal(
        robot.slotine_li_regressor(list(q), list(v), tuple(v_r), a_r), expected
    )
    q32 = q.astype(np.float32)
    np.testing.assert_array_equal(robot.rnea(q32, v, a), robot.rnea(q32.astype(np.float64), v, a))
    np.testing.assert_array_equal(robot.gravity([0, 0, 0, 0, 0, 0]), robot.gravity(np.zeros(6)))


@pytest.mark.parametrize(
    ("bad_q", "shape"), [(np.zeros(6), (6,)), (np.zeros((7, 1)), (7, 1)), (0.0, ())]
)
def test_wrong_shape_q_raises_shape_error(
    cached_robot: Callable[[str], Robot], bad_q: object, shape: tuple[int, ...]
) -> None:
    """mass_matrix with a wrong-shape q raises ShapeError naming q, the expected and got shape."""
    robot = cached_robot("panda")
    with pytest.raises(ShapeError) as info:
        robot.mass_matrix(bad_q)
    message = str(info.value)
    assert message.startswith("q ")
    assert "(7,)" in message and str(shape) in message
    assert isinstance(info.value, InvalidInput) and isinstance(info.value, ValueError)
    assert isinstance(info.value, RfelError)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_v_raises(cached_robot: Callable[[str], Robot], bad: float) -> None:
    """A NaN or infinity in v raises NonFiniteInput naming v and the offending entry."""
    robot = cached_robot("panda")
    q, v, a, v_r, a_r = next(states(robot))
    v[3] = bad
    for call in (
        lambda: robot.coriolis_matrix(q, v),
        lambda: robot.rnea(q, v, a),
        lambda: robot.regressor(q, v, a),
        lambda: robot.slotine_li_regressor(q, v, v_r, a_r),
    ):
        with pytest.raises(NonFiniteInput) as info:
            call()
        assert str(info.value).startswith("v must be finite")
        assert "entry 3" in str(info.value)
        assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("name", ["twolink", "panda"])  # the scalar and the stacked check
def test_every_slotine_li_argument_is_checked(
    cached_robot: Callable[[str], Robot], name: str
) -> None:
    """slotine_li_regressor names whichever of q, v, v_r, a_r is wrong (shape or NaN)."""
    robot = cached_robot(name)
    n = robot.nv
    q, v, _, v_r, a_r = next(states(robot))
    good = [q, v, v_r, a_r]
    for k, arg in enumerate(("q", "v", "v_r", "a_r")):
        args = [x.copy() for x in good]
        args[k] = np.zeros(n + 1)
        with pytest.raises(ShapeError, match=rf"^{arg} must have shape \({n},\)"):
            robot.slotine_li_regressor(*args)
        args = [x.copy() for x in good]
        args[k][1] = np.nan
        with pytest.raises(NonFiniteInput, match=rf"^{arg} must be finite; entry 1"):
            robot.slotine_li_regressor(*args)
        args = [x.copy() for x in good]
        args[k][0], args[(k + 1) % 4][1] = np.inf, -np.inf  # they cancel to NaN in a sum
        with pytest.raises(NonFiniteInput, match=r" must be finite; entry [01]"):
            robot.slotine_li_regressor(*args)
        args = [x.copy() for x in good]
        args[k][0] = np.inf
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # numpy's own warnings do not replace the error
            with pytest.raises(NonFiniteInput, match=rf"^{arg} must be finite; entry 0 is inf"):
                robot.slotine_li_regressor(*args)
    # the total length is right, the split is not: still named
    with pytest.raises(ShapeError, match=rf"^q must have shape \({robot.nq},\)"):
        robot.slotine_li_regressor(np.zeros(robot.nq + 1), np.zeros(n - 1), v_r, a_r)


def test_slotine_li_regressor_takes_huge_finite_inputs(
    cached_robot: Callable[[str], Robot],
) -> None:
    """Finite inputs whose sum overflows are not refused (the check's own overflow goes to the
    precise checks, which pass): the result is still the exact Slotine–Li regressor."""
    robot = cached_robot("panda")
    _, v, _, v_r, a_r = next(states(robot))
    q = np.full(robot.nq, 1e308)  # revolute joints: the regressor stays finite
    y = robot.slotine_li_regressor(q, v, v_r, a_r)
    u, zero = 0.5 * (v + v_r), np.zeros(robot.nv)
    # Y(q, u, a_r) - [Y(q, u - v_r, 0) - Y(q, 0, 0)]: the second term without gravity
    expected = robot.regressor(q, u, a_r) - robot.regressor(q, u - v_r, zero)
    expected += robot.regressor(q, zero, zero)
    assert np.isfinite(y).all()
    np.testing.assert_allclose(y, expected, rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    "bad", [["a", "b"], [1 + 2j, 0.0], np.array([1 + 2j, 0.0]), [[1.0], [2.0, 3.0]], None]
)
def test_non_numeric_input_raises_invalid_input(
    cached_robot: Callable[[str], Robot], bad: object
) -> None:
    """Strings, complex numbers, ragged lists and None for q raise InvalidInput naming q."""
    robot = cached_robot("twolink")
    with pytest.raises(InvalidInput, match=r"^q "):
        robot.gravity(bad)


@pytest.mark.parametrize("name", ["twolink", "panda"])
@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_copied_robot_regressors_follow_new_inputs(
    cached_robot: Callable[[str], Robot], name: str, how: str
) -> None:
    """A copied (or unpickled) Robot's Slotine–Li regressor equals the original's on inputs
    given after the copy: its stacking buffers are its own, not stale copies of views."""
    import copy
    import pickle

    robot = cached_robot(name)
    rng = np.random.default_rng(5)

    def inputs() -> tuple[np.ndarray, ...]:
        q = pin.integrate(robot.model, pin.neutral(robot.model), rng.normal(size=robot.nv))
        return (q, *(rng.normal(size=robot.nv) for _ in range(3)))

    robot.slotine_li_regressor(*inputs())
    twin = copy.deepcopy(robot) if how == "deepcopy" else pickle.loads(pickle.dumps(robot))
    for _ in range(3):
        args = inputs()
        np.testing.assert_array_equal(
            twin.slotine_li_regressor(*args), robot.slotine_li_regressor(*args)
        )


# ---------------------------------------------------------------------------- a one-joint arm
def _tip_pendulum(tmp_path: object) -> Robot:
    """A 1-DOF pendulum about world ``y`` whose end effector ``tip`` hangs 0.4 m below the
    axis (urdf_models.tip_pendulum; the frame is off the axis so the position Jacobian is
    non-zero)."""
    from pathlib import Path

    import urdf_models as um

    from rfel_pin import load_robot

    path = um.write(Path(str(tmp_path)) / "tip_pendulum.urdf", um.tip_pendulum())
    return load_robot(path, ee_frame="tip")


def test_one_joint_arm_kinematics_have_the_documented_shapes(tmp_path: object) -> None:
    """On nv = 1, ee_jacobian is (6, 1) (Pinocchio alone gives (6,)): its linear column is the
    central difference of ee_position, its angular column the joint axis (0, 1, 0); Jdot v
    is (6,) and matches the second difference; the pose helpers keep their shapes."""
    robot = _tip_pendulum(tmp_path)
    assert (robot.nq, robot.nv) == (1, 1)
    h = 1e-5
    for angle in (-1.2, 0.0, 0.3, 2.0):
        q, v = np.array([angle]), np.array([0.7])
        jac = robot.ee_jacobian(q)
        assert jac.shape == (6, 1)
        x0 = robot.ee_position(q)
        x_plus, x_minus = robot.ee_position(q + h * v), robot.ee_position(q - h * v)
        np.testing.assert_allclose(jac[:3, 0], (x_plus - x_minus) / (2 * h * v[0]), atol=1e-8)
        np.testing.assert_allclose(jac[3:, 0], [0.0, 1.0, 0.0], atol=1e-12)
        # the tip is 0.4 m from the axis: |J_lin| = 0.4 m/rad
        assert np.linalg.norm(jac[:3, 0]) == pytest.approx(0.4, rel=1e-12)
        jdot_v = robot.ee_jdot_qdot(q, v)
        assert jdot_v.shape == (6,)
        np.testing.assert_allclose(jdot_v[:3], (x_plus - 2 * x0 + x_minus) / h**2, atol=1e-4)
        assert x0.shape == (3,) and robot.ee_pose(q).homogeneous.shape == (4, 4)
    assert robot.mass_matrix(q).shape == (1, 1) and robot.coriolis_matrix(q, v).shape == (1, 1)


def test_circle_on_a_one_joint_arm_is_refused_with_the_reason(tmp_path: object) -> None:
    """The Cartesian circle refuses a 1-DOF arm (whose tip does sweep a plane) with a typed
    UnreachableTrajectory giving the real reason, not "leaves the reach": nv = 1, the joint,
    that a circle needs at least 2 joints, and a joint-space trajectory to use, which runs.
    Also with an explicit centre and for the paper's circle."""
    from rfel_pin import CircleTrajectory, JointTrajectory
    from rfel_pin.exceptions import UnreachableTrajectory

    robot = _tip_pendulum(tmp_path)
    attempts = (
        lambda: CircleTrajectory(robot),
        lambda: CircleTrajectory(robot, center=[0.0, 0.0, -0.4], radius=0.05),
        lambda: CircleTrajectory.paper(robot),
    )
    for attempt in attempts:
        with pytest.raises(UnreachableTrajectory) as info:
            attempt()
        message = str(info.value)
        for part in ("nv = 1", "'swing'", "at least 2 joints", "JointTrajectory.sinusoid("):
            assert part in message
        assert "reach" not in message and "no default circle" not in message
    # the advice is code that works on this arm
    traj = JointTrajectory.sinusoid(robot, amplitude=0.5, frequency=0.5)
    assert traj.sample(0.25).q_d.shape == (1,)


def test_one_joint_arm_regressors_are_matrices(tmp_path: object) -> None:
    """On nv = 1 the regressors are (1, 10) and (1, 12) with friction (Pinocchio alone gives
    a (10,) vector, and the friction columns could not be appended), and still reproduce
    rnea and M a_r + C v_r + g + F_v w + F_c tanh(w / v_eps) computed here."""
    robot = _tip_pendulum(tmp_path)
    pi = robot.parameters()
    fv, fc = 0.3, 0.2
    pi_f = np.concatenate([pi, [fv], [fc]])
    for q, v, a, v_r, a_r in states(robot, n=4):
        y, y_f = robot.regressor(q, v, a), robot.regressor(q, v, a, friction=True)
        assert y.shape == (1, 10) and y_f.shape == (1, 12)
        np.testing.assert_allclose(y @ pi, robot.rnea(q, v, a), atol=TOL)
        f = fv * v + fc * np.tanh(v / COULOMB_SMOOTHING)
        np.testing.assert_allclose(y_f @ pi_f, robot.rnea(q, v, a) + f, atol=TOL)
        y_sl = robot.slotine_li_regressor(q, v, v_r, a_r, friction=True)
        assert y_sl.shape == (1, 12) and robot.slotine_li_regressor(q, v, v_r, a_r).shape == (1, 10)
        expected = robot.mass_matrix(q) @ a_r + robot.coriolis_matrix(q, v) @ v_r + robot.gravity(q)
        f_r = fv * v_r + fc * np.tanh(v_r / COULOMB_SMOOTHING)
        np.testing.assert_allclose(y_sl @ pi_f, expected + f_r, atol=TOL)


def test_one_joint_slotine_li_unchecked_is_a_matrix_on_both_branches(tmp_path: object) -> None:
    """The per-step Slotine–Li regressor (Robot.slotine_li_unchecked, and so
    PinocchioBasis(friction=False).slotine_li) is (1, 10) on nv = 1, on the two-call branch
    and on the one-call branch ``v_r is v`` (Pinocchio alone gives (10,), which only
    worked by broadcasting); ``Y theta == M a_r + C v_r + g`` from Robot.mass_matrix,
    coriolis_matrix and gravity."""
    from rfel_pin.bases import PinocchioBasis

    robot = _tip_pendulum(tmp_path)
    theta = robot.parameters()
    basis = PinocchioBasis(robot, friction=False)
    data = robot.model.createData()
    for q, v, _, v_r, a_r in states(robot, n=4):
        for w in (v_r, v):  # w is v: the one-call branch, c(v, v)
            expected = robot.mass_matrix(q) @ a_r + robot.coriolis_matrix(q, v) @ w
            expected += robot.gravity(q)
            for y in (
                robot.slotine_li_unchecked(data, q, v, w, a_r),
                basis.slotine_li(q, v, w, a_r),
            ):
                assert y.shape == (1, 10)
                np.testing.assert_allclose(y @ theta, expected, atol=TOL)


def test_one_joint_basis_classic_is_a_matrix(tmp_path: object) -> None:
    """PinocchioBasis.classic (FEL's basis, eq. 4) is (1, 10) and (1, 12) with friction on
    nv = 1, and reproduces rnea plus F_v v + F_c tanh(v / v_eps) computed here."""
    from rfel_pin.bases import PinocchioBasis

    robot = _tip_pendulum(tmp_path)
    fv, fc = 0.3, 0.2
    theta = robot.parameters()
    for q, v, a, _, _ in states(robot, n=4):
        rigid = PinocchioBasis(robot, friction=False).classic(q, v, a)
        full = PinocchioBasis(robot, friction=True).classic(q, v, a)
        assert rigid.shape == (1, 10) and full.shape == (1, 12)
        np.testing.assert_allclose(rigid @ theta, robot.rnea(q, v, a), atol=TOL)
        f = fv * v + fc * np.tanh(v / COULOMB_SMOOTHING)
        np.testing.assert_allclose(
            full @ np.concatenate([theta, [fv, fc]]), robot.rnea(q, v, a) + f, atol=TOL
        )
