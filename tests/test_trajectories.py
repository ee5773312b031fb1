"""Tests of rfel_pin.trajectories: the paper's circle (36), default circles, joint trajectories."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from rfel_pin import InvalidInput, Robot, UnreachableTrajectory, list_robots, load_robot
from rfel_pin.exceptions import NonFiniteInput, ShapeError
from rfel_pin.trajectories import CircleTrajectory, JointTrajectory, Trajectory
from rfel_pin.trajectories.circle import LIMIT_MARGIN, SIGMA_MIN_FRACTION

MIXED = Path(__file__).resolve().parent / "data" / "mixed_joints.urdf"
_ROBOTS: dict[str, Robot] = {}


def robot(spec: str) -> Robot:
    """Load a robot once per test module (meshes make loading slow)."""
    if spec not in _ROBOTS:
        _ROBOTS[spec] = load_robot(MIXED if spec == "mixed_joints" else spec)
    return _ROBOTS[spec]


@pytest.fixture(scope="module")
def paper() -> CircleTrajectory:
    return CircleTrajectory.paper(robot("twolink"))


def eq36(t: float) -> np.ndarray:
    """The paper's circle (36) in the world x-z plane [m], T = 2 s."""
    return np.array([1.0 + 0.2 * math.sin(math.pi * t), 0.0, 0.4 + 0.2 * math.cos(math.pi * t)])


def assert_consistent(traj: Trajectory, ts: np.ndarray, h: float = 1e-5, rtol: float = 1e-5):
    """Central differences of q_d (via pin.difference) and v_d match v_d and a_d."""
    model = traj.robot.model
    for t in ts:
        q, v, a = traj.sample(t)
        q_p, v_p, _ = traj.sample(t + h)
        q_m, v_m, _ = traj.sample(t - h)
        v_fd = pin.difference(model, q_m, q_p) / (2 * h)
        a_fd = (v_p - v_m) / (2 * h)
        assert np.linalg.norm(v_fd - v) <= rtol * max(1.0, float(np.linalg.norm(v)))
        assert np.linalg.norm(a_fd - a) <= rtol * max(1.0, float(np.linalg.norm(a)))


# ---------------------------------------------------------------------------------- paper circle
def test_paper_circle_is_eq36(paper):
    """The end effector at q_d(t) lies on eq. (36) to 1e-6 m at many times, over two periods."""
    r = robot("twolink")
    assert paper.period == 2.0 and paper.radius == 0.2
    np.testing.assert_array_equal(paper.center, [1.0, 0.0, 0.4])
    for t in np.linspace(0.0, 4.0, 161):
        q_d = paper.sample(t).q_d
        assert np.linalg.norm(r.ee_position(q_d) - eq36(t)) < 1e-6
        np.testing.assert_allclose(paper.cartesian(t), eq36(t), atol=1e-12)


def test_paper_circle_branch_and_start(paper):
    """Without q_start the twolink uses the q2 > 0 branch; q_start is q_d(0) on the circle."""
    assert paper.q_start[1] > 0
    np.testing.assert_array_equal(paper.q_start, paper.sample(0.0).q_d)
    np.testing.assert_allclose(
        robot("twolink").ee_position(paper.q_start), [1.0, 0, 0.6], atol=1e-9
    )
    other = CircleTrajectory.paper(robot("twolink"), q_start=[1.5, -1.9])
    assert other.q_start[1] < 0
    assert other.max_cartesian_error < 1e-6


def test_paper_circle_derivatives_consistent(paper):
    """v_d and a_d are the time derivatives of q_d and v_d (central differences, 1e-5)."""
    assert_consistent(paper, np.linspace(0.0, 2.0, 41))


def test_paper_circle_cartesian_acceleration(paper):
    """J v_d = xdot_d and J a_d + Jdot v_d = xddot_d of eq. (36) (the IK's a_d equation)."""
    r, w = robot("twolink"), math.pi
    for t in np.linspace(0.0, 2.0, 17):
        q, v, a = paper.sample(t)
        jac = r.ee_jacobian(q)[:3]
        xdot = 0.2 * w * np.array([math.cos(w * t), 0.0, -math.sin(w * t)])
        xddot = -0.2 * w**2 * np.array([math.sin(w * t), 0.0, math.cos(w * t)])
        np.testing.assert_allclose(jac @ v, xdot, atol=1e-7)
        np.testing.assert_allclose(jac @ a + r.ee_jdot_qdot(q, v)[:3], xddot, atol=1e-6)


def test_paper_circle_periodic(paper):
    """sample(t + T) equals sample(t)."""
    for t in (0.0, 0.37, 1.5, 13.9):
        for x, y in zip(paper.sample(t), paper.sample(t + paper.period), strict=True):
            np.testing.assert_allclose(x, y, atol=1e-9)


def test_sample_many_matches_sample(paper):
    """sample_many stacks sample; cartesian_many stacks cartesian."""
    ts = np.linspace(-1.0, 3.0, 9)
    q, v, a = paper.sample_many(ts)
    assert q.shape == (9, 2) and v.shape == (9, 2) and a.shape == (9, 2)
    for i, t in enumerate(ts):
        for stacked, single in zip((q, v, a), paper.sample(t), strict=True):
            np.testing.assert_allclose(stacked[i], single, atol=1e-12)
    np.testing.assert_allclose(paper.cartesian_many(ts), [eq36(t) for t in ts], atol=1e-12)


def test_sample_outputs_and_repr(paper):
    """sample returns float64 arrays of shapes (nq,), (nv,), (nv,); repr shows the circle."""
    q, v, a = paper.sample(0.3)
    assert q.dtype == v.dtype == a.dtype == np.float64
    assert q.shape == v.shape == a.shape == (2,)
    text = repr(paper)
    assert "CircleTrajectory" in text and "radius=0.2" in text and "period=2" in text
    with pytest.raises(NonFiniteInput, match="t"):
        paper.sample(float("nan"))


def test_center_as_xz_pair():
    """A 2-vector centre is (x, z) in the paper's vertical plane."""
    traj = CircleTrajectory(robot("twolink"), (1.0, 0.4), 0.2, 2.0, (0, 1, 0), q_start=[0, 1.6])
    np.testing.assert_array_equal(traj.center, [1.0, 0.0, 0.4])


def test_posture_resolves_redundancy():
    """On the redundant threelink two postures give two joint paths, both on the circle."""
    r = robot("threelink")
    a = CircleTrajectory(r, (0.8, 0, 0.4), 0.15, 2.0, (0, 1, 0), posture=[0.3, 0.8, 0.8])
    b = CircleTrajectory(r, (0.8, 0, 0.4), 0.15, 2.0, (0, 1, 0), posture=[1.2, -0.8, -0.8])
    assert np.linalg.norm(a.q_start - b.q_start) > 0.5
    for traj in (a, b):
        for t in np.linspace(0, 2, 13):
            assert np.linalg.norm(r.ee_position(traj.sample(t).q_d) - traj.cartesian(t)) < 1e-6
        assert_consistent(traj, np.linspace(0, 2, 7))


# ---------------------------------------------------------------------------------- default circles
@pytest.mark.parametrize("name", [*list_robots(), "mixed_joints"])
def test_default_circle(name):
    """The default circle stays in the limits, at <= 0.5 x URDF speeds, well conditioned, exact."""
    r = robot(name)
    traj = CircleTrajectory(r)
    assert traj.period >= 2.0 and 0.05 <= traj.radius <= 0.2
    ts = np.linspace(0.0, traj.period, 150, endpoint=False)
    q, v, a = traj.sample_many(ts)
    lo, hi = r.lower_limit, r.upper_limit
    bounded = np.isfinite(lo) & np.isfinite(hi)
    for j in range(1, r.model.njoints):  # continuous joints' (cos, sin) have no limits
        joint = r.model.joints[j]
        if joint.nq != joint.nv:
            bounded[joint.idx_q : joint.idx_q + joint.nq] = False
    pad = LIMIT_MARGIN * np.minimum(hi - lo, 2 * np.pi) * 0.99
    assert np.all(q[:, bounded] >= lo[bounded] + pad[bounded])
    assert np.all(q[:, bounded] <= hi[bounded] - pad[bounded])
    assert np.all(np.abs(v) <= 0.5 * r.velocity_limit * (1 + 1e-6))
    reach = traj._kin.reach
    basis = traj._kin.task_basis
    for qk in q[::10]:
        sigma = np.linalg.svd(basis.T @ r.ee_jacobian(qk)[:3], compute_uv=False)[-1]
        assert sigma >= SIGMA_MIN_FRACTION * reach
    errors = [
        np.linalg.norm(r.ee_position(qk) - traj.cartesian(t)) for qk, t in zip(q, ts, strict=True)
    ]
    assert max(errors) < 1e-6
    assert_consistent(traj, ts[::15])
    for x, y in zip(traj.sample(0.1), traj.sample(0.1 + traj.period), strict=True):
        np.testing.assert_allclose(x, y, atol=1e-9)


# ---------------------------------------------------------------------------------- errors
def test_unreachable_circle_mentions_reach():
    """A centre 5 m away from the twolink (reach 2 m) raises UnreachableTrajectory."""
    with pytest.raises(UnreachableTrajectory, match="reach"):
        CircleTrajectory(robot("twolink"), center=(5.0, 0.0, 0.4), radius=0.2, normal=(0, 1, 0))


def test_circle_out_of_plane_of_planar_arm():
    """The twolink moves in the x-z plane: a horizontal circle is refused, naming the plane."""
    with pytest.raises(UnreachableTrajectory, match="plane"):
        CircleTrajectory(robot("twolink"), (1.0, 0.0, 0.4), 0.2, 2.0, normal=(0, 0, 1))
    with pytest.raises(UnreachableTrajectory, match="plane"):
        CircleTrajectory(robot("twolink"), (1.0, 0.3, 0.4), 0.2, 2.0, normal=(0, 1, 0))


def test_circle_near_singularity():
    """A circle grazing the twolink's full extension is refused for its conditioning."""
    with pytest.raises(UnreachableTrajectory, match="singularity"):
        CircleTrajectory(robot("twolink"), (1.799, 0, 0), 0.2, 2.0, (0, 1, 0), q_start=[0, 1])


def test_circle_winding_around_a_joint():
    """A circle around the twolink's base would turn joint 1 by 2 pi: refused, naming it."""
    with pytest.raises(UnreachableTrajectory, match="joint1"):
        CircleTrajectory(robot("twolink"), (0.1, 0.0, 0.0), 0.2, 2.0, (0, 1, 0))


def test_period_too_short_for_velocity_limits():
    """A period that needs joint speeds above the URDF limits raises, suggesting a period."""
    with pytest.raises(UnreachableTrajectory, match="velocity limit"):
        CircleTrajectory(robot("twolink"), (1.0, 0.0, 0.4), 0.2, 0.01, (0, 1, 0))


@pytest.mark.parametrize(
    ("kwargs", "error", "name"),
    [
        ({"radius": -0.1}, InvalidInput, "radius"),
        ({"radius": 0.0}, InvalidInput, "radius"),
        ({"radius": "big"}, InvalidInput, "radius"),
        ({"period": 0.0}, InvalidInput, "period"),
        ({"period": float("inf")}, NonFiniteInput, "period"),
        ({"center": (1.0, 0.0, 0.4, 1.0)}, ShapeError, "center"),
        ({"center": (1.0, float("nan"), 0.4)}, NonFiniteInput, "center"),
        ({"center": "here"}, InvalidInput, "center"),
        ({"normal": (0.0, 0.0, 0.0)}, InvalidInput, "normal"),
        ({"normal": (0.0, 1.0)}, ShapeError, "normal"),
        ({"q_start": (0.0, 1.0, 2.0)}, ShapeError, "q_start"),
        ({"posture": (0.0, float("nan"))}, NonFiniteInput, "posture"),
    ],
)
def test_bad_circle_arguments(kwargs, error, name):
    """Bad arguments raise the typed error naming the argument."""
    with pytest.raises(error, match=name):
        CircleTrajectory(robot("twolink"), **kwargs)


def test_continuous_joint_may_turn_whole_revolutions():
    """A circle around a continuous joint's axis turns it once per period, consistently."""
    r = robot("mixed_joints")
    q = r.integrate(r.neutral(), [0.0, 0.0, 0.5, 0.0])
    x = r.ee_position(q)
    traj = CircleTrajectory(r, (0, 0, x[2]), float(np.hypot(x[0], x[1])), 3.0, (0, 0, 1), q_start=q)
    ts = np.linspace(0.0, 6.0, 25)
    for t in ts:
        assert np.linalg.norm(r.ee_position(traj.sample(t).q_d) - traj.cartesian(t)) < 1e-6
    np.testing.assert_allclose(traj.sample(1.0).v_d, [0, 2 * np.pi / 3.0, 0, 0], atol=1e-9)
    assert_consistent(traj, ts)
    np.testing.assert_allclose(traj.sample_many(ts).q_d, [traj.sample(t).q_d for t in ts])


def test_unnormalised_continuous_configuration_refused():
    """A q_start whose continuous joint (cos, sin) is not unit norm is refused."""
    r = robot("mixed_joints")
    q = r.neutral()
    q[1:3] = (2.0, 0.0)
    with pytest.raises(InvalidInput, match="q_start"):
        CircleTrajectory(r, q_start=q)


def test_multi_dof_joint_refused():
    """A robot with a spherical joint is refused with a message naming the joint."""
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    model.appendBodyToJoint(jid, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    tip = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.5]))
    model.addFrame(pin.Frame("tip", jid, 0, tip, pin.FrameType.OP_FRAME))
    with pytest.raises(InvalidInput, match="ball"):
        CircleTrajectory(Robot(model, ee_frame="tip"))


# ---------------------------------------------------------------------------------- joint space
def test_sinusoid_exact_and_consistent():
    """The sinusoid has exact derivatives, the period 1/f and starts at q0."""
    r = robot("threelink")
    traj = JointTrajectory.sinusoid(r, amplitude=0.3, frequency=0.5, q0=[0.1, 0.2, 0.3])
    assert traj.period == 2.0
    np.testing.assert_allclose(traj.q_start, [0.1, 0.2, 0.3])
    assert traj.cartesian(0.0) is None and traj.cartesian_many([0.0, 1.0]) is None
    assert_consistent(traj, np.linspace(0, 2, 9))
    q, v, _ = traj.sample(0.5)  # quarter period: at the top, at rest
    np.testing.assert_allclose(q, [0.4, 0.5, 0.6])
    np.testing.assert_allclose(v, 0.0, atol=1e-12)
    assert "JointTrajectory" in repr(traj)


def test_sinusoid_continuous_joints():
    """On an arm with continuous joints q_d stays normalised and derivatives are consistent."""
    r = robot("mixed_joints")
    traj = JointTrajectory.sinusoid(r, [0.1, 2.5, 0.5, 3.0], 0.7)
    for t in np.linspace(0, 2, 11):
        assert pin.isNormalized(r.model, traj.sample(t).q_d, 1e-12)
    assert_consistent(traj, np.linspace(0, 2, 9))


@pytest.mark.parametrize("name", ["twolink", "panda", "mixed_joints"])
def test_sinusoid_sample_many_is_sample_stacked(name: str) -> None:
    """The sinusoid samples a chunk of times at once with exactly the numbers of sample(t)
    (the simulator samples by chunks), continuous joints (nq != nv) included."""
    r = robot(name)
    freq = np.linspace(0.3, 0.9, r.nv)  # one frequency per joint: no period
    traj = JointTrajectory.sinusoid(r, 0.05, freq)
    ts = np.arange(0, 3000) * 1e-3 + 0.1234
    stacked = traj.sample_many(ts)
    for got, want in zip(stacked, Trajectory.sample_many(traj, ts), strict=True):
        np.testing.assert_array_equal(got, want)
    assert [a.shape for a in stacked] == [(3000, r.nq), (3000, r.nv), (3000, r.nv)]
    assert [a.shape for a in traj.sample_many([])] == [(0, r.nq), (0, r.nv), (0, r.nv)]
    with pytest.raises(NonFiniteInput, match="^ts must be finite"):
        traj.sample_many([0.0, np.nan])


def test_sinusoid_checks():
    """Negative amplitude, zero frequency and limit violations are refused, naming them."""
    r = robot("twolink")
    with pytest.raises(InvalidInput, match="amplitude"):
        JointTrajectory.sinusoid(r, -0.1, 1.0)
    with pytest.raises(InvalidInput, match="frequency"):
        JointTrajectory.sinusoid(r, 0.1, [1.0, 0.0])
    with pytest.raises(InvalidInput, match="joint2"):
        JointTrajectory.sinusoid(r, [0.1, 1.0], 1.0, q0=[0.0, 2.5])
    assert JointTrajectory.sinusoid(r, 0.1, [1.0, 2.0]).period is None


def test_joint_trajectory_finite_differences():
    """Missing v_fn / a_fn come from finite differences, close to the exact derivatives."""
    r = robot("twolink")
    exact = JointTrajectory.sinusoid(r, [0.4, 0.7], [0.5, 1.3])

    def q_fn(t):
        return exact.sample(t).q_d

    def v_fn(t):
        return exact.sample(t).v_d

    only_q = JointTrajectory(r, q_fn)
    with_v = JointTrajectory(r, q_fn, v_fn)
    for t in np.linspace(0, 3, 7):
        _, v, a = exact.sample(t)
        np.testing.assert_allclose(only_q.sample(t).v_d, v, atol=1e-6)
        np.testing.assert_allclose(only_q.sample(t).a_d, a, atol=1e-4)
        np.testing.assert_allclose(with_v.sample(t).a_d, a, atol=1e-6)
    q, v, a = only_q.sample_many([0.0, 0.5])
    assert q.shape == v.shape == a.shape == (2, 2)


def test_joint_trajectory_shape_checks():
    """Callables returning wrong shapes or non-finite values, or not callable, are refused."""
    r = robot("twolink")

    def zero(t):
        return np.zeros(2)

    with pytest.raises(ShapeError, match="q_fn"):
        JointTrajectory(r, lambda t: np.zeros(3))
    with pytest.raises(ShapeError, match="v_fn"):
        JointTrajectory(r, zero, lambda t: np.zeros((2, 1)))
    with pytest.raises(NonFiniteInput, match="a_fn"):
        JointTrajectory(r, zero, zero, lambda t: np.full(2, np.nan))
    with pytest.raises(InvalidInput, match="q_fn"):
        JointTrajectory(r, [0.0, 0.0])
    with pytest.raises(InvalidInput, match="period"):
        JointTrajectory(r, zero, period=-1.0)
    with pytest.raises(InvalidInput, match="fd_step"):
        JointTrajectory(r, zero, fd_step=0.0)


def test_trajectory_is_abstract():
    """Trajectory cannot be instantiated without sample."""
    with pytest.raises(TypeError):
        Trajectory(robot("twolink"))


def test_a_circle_needs_two_joints_moving_the_end_effector(tmp_path: Path) -> None:
    """The circle is refused with the reason, not a failure of the reach or IK, when fewer
    than 2 joints move the end effector's position: on a 2-DOF arm whose end effector is
    carried by its first joint only (the second kept with ``locked_joints=[]``: nv = 2, one
    joint), and with the end effector on the last joint's axis (rank 1 at each
    configuration); with a tool frame 0.1 m off that axis the circle builds."""
    import urdf_models as um

    bodies = [um.Body("j1", axis=(0.0, 1.0, 0.0)), um.Body("j2", axis=(0.0, 1.0, 0.0))]
    tool = (
        '  <joint name="tool_weld" type="fixed"><parent link="j2_link"/><child link="tool"/>'
        '<origin xyz="0 0 0.1"/></joint>\n  <link name="tool"/>'
    )
    path = um.write(tmp_path / "bent.urdf", um.arm("bent", bodies, tool))
    cases = {
        "j1_link": ("nv = 2 and 1 joint ('j1')", "at least 2 joints"),
        "j2_link": ("rank 1 at each", "at least 2 joints", "off the last joint's axis"),
    }
    for frame, parts in cases.items():
        with pytest.raises(UnreachableTrajectory) as info:
            CircleTrajectory(load_robot(path, ee_frame=frame, locked_joints=[]))
        message = str(info.value)
        assert all(part in message for part in parts) and "reach" not in message, message
    assert CircleTrajectory(load_robot(path, ee_frame="tool")).radius > 0


# ---------------------------------------------------------------------- your own trajectory
class Plain:
    """The motion of ``inner`` as a class of one's own: ``sample(t)`` and ``period``, plus
    ``cartesian(t)`` only when ``inner`` has a Cartesian target."""

    def __init__(self, inner: Trajectory) -> None:
        self.inner, self.period = inner, inner.period
        if inner.cartesian(0.0) is not None:
            self.cartesian = inner.cartesian

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return tuple(np.array(part) for part in self.inner.sample(t))  # type: ignore[return-value]


def test_trajectory_like_is_exported_and_checks_for_sample() -> None:
    """TrajectoryLike is exported at the top level; an object with sample(t) is one, whether
    or not it subclasses Trajectory, and an object without it is not."""
    import rfel_pin
    from rfel_pin.trajectories import TrajectoryLike

    assert rfel_pin.TrajectoryLike is TrajectoryLike and "TrajectoryLike" in rfel_pin.__all__
    joint = JointTrajectory.sinusoid(robot("twolink"))
    assert isinstance(joint, TrajectoryLike) and isinstance(Plain(joint), TrajectoryLike)
    assert not isinstance(object(), TrajectoryLike)


@pytest.mark.parametrize("kind", ["joint", "circle"])
def test_a_plain_object_and_the_library_trajectory_give_the_same_result(kind: str) -> None:
    """The same motion as a library trajectory and as a plain class (sample, period and, for
    the circle, cartesian): equal recorded series, metrics and window.  Without a Cartesian
    target both have x_d NaN and NaN Cartesian metrics; with one, both are finite."""
    from rfel_pin import RobustFEL, simulate

    arm = robot("twolink")
    library = JointTrajectory.sinusoid(arm) if kind == "joint" else CircleTrajectory.paper(arm)
    runs = [simulate(arm, RobustFEL(arm, dt=1e-3), traj, 2.0) for traj in (library, Plain(library))]
    for name in ("q", "e", "x_d", "tau"):
        np.testing.assert_allclose(getattr(runs[1], name), getattr(runs[0], name), atol=1e-12)
    assert runs[0].meta["metrics_window"] == runs[1].meta["metrics_window"]
    assert runs[0].meta["metrics_window"]["source"] == "period"
    metrics = [run.metrics() for run in runs]
    assert metrics[0].keys() == metrics[1].keys()
    for key, value in metrics[0].items():
        assert metrics[1][key] == pytest.approx(value, rel=1e-9, nan_ok=True), key
    cartesian = [metrics[0][key] for key in ("rms_cart", "rms_cart_last", "max_cart")]
    if kind == "joint":
        assert np.isnan(runs[1].x_d).all() and all(math.isnan(v) for v in cartesian)
    else:
        assert np.isfinite(runs[1].x_d).all() and all(0 < v < 0.01 for v in cartesian)
    assert all(math.isfinite(m["rms_joint_last"]) for m in metrics)


class Stacked(Plain):
    """:class:`Plain` with ``sample_many``, counting the times each method is asked for."""

    def __init__(self, inner: Trajectory) -> None:
        super().__init__(inner)
        self.single, self.times = 0, []

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        self.single += 1
        return super().sample(t)

    def sample_many(self, ts: np.ndarray) -> tuple[np.ndarray, ...]:
        self.times += list(ts)
        return tuple(self.inner.sample_many(ts))


def test_sample_many_of_a_plain_object_is_used_in_chunks_up_to_the_last_step() -> None:
    """A plain object with sample_many is sampled by it (sample only for simulate's check at
    t = 0), at exactly the loop's times when Reference knows the run's steps, and gives the
    references of sample(t)."""
    from rfel_pin.simulation.recording import Reference

    arm = robot("twolink")
    joint = JointTrajectory.sinusoid(arm)
    traj = Stacked(joint)
    reference = Reference(traj, 1e-3, arm, steps=601)
    rows = [reference.at(k) for k in range(601)]
    assert traj.single == 0 and len(traj.times) == 601
    assert traj.times == [k * 1e-3 for k in range(601)]
    for k in (0, 255, 256, 600):
        expected = joint.sample(k * 1e-3)
        for got, want in zip(rows[k][:3], expected, strict=True):
            np.testing.assert_array_equal(got, want)
        assert rows[k][3] is None


def test_sample_many_of_the_wrong_shape_is_a_shape_error() -> None:
    """sample_many returning one row fewer than the times asked is a ShapeError naming it."""
    from rfel_pin.simulation.recording import Reference

    arm = robot("twolink")
    traj = Stacked(JointTrajectory.sinusoid(arm))
    traj.sample_many = lambda ts: tuple(p[:-1] for p in traj.inner.sample_many(ts))  # type: ignore[method-assign]
    with pytest.raises(ShapeError, match=r"sample_many\(ts\) q_d must have shape \(256, 2\)"):
        Reference(traj, 1e-3, arm).at(0)


def test_sample_many_may_return_nested_lists() -> None:
    """sample_many giving nested lists (not arrays) runs in simulate and records the same
    references as the arrays would."""
    from rfel_pin import PD, simulate

    arm = robot("twolink")
    arrays, lists = Stacked(JointTrajectory.sinusoid(arm)), Stacked(JointTrajectory.sinusoid(arm))
    lists.sample_many = lambda ts: tuple(p.tolist() for p in lists.inner.sample_many(ts))  # type: ignore[method-assign]
    runs = [simulate(arm, PD(arm, dt=1e-3), traj, 0.3) for traj in (arrays, lists)]
    for name in ("q_d", "v_d", "q", "tau"):
        np.testing.assert_array_equal(getattr(runs[1], name), getattr(runs[0], name))
