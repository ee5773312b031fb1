"""MujocoPlant (issue 15): the same arm in MuJoCo gives the Pinocchio plant's trajectory.

The oracle of the equivalence tests is the other engine (Pinocchio's RK4 :class:`Plant`),
driven by the same controller in a short loop of the tests' own around ``controller.step``;
the friction, limit and contact tests check physical properties against formulas.
"""

from __future__ import annotations

import copy
import importlib.util
import inspect
import pickle
import re
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from rfel_pin import CircleTrajectory, RobustFEL, Scenario, load_robot
from rfel_pin.exceptions import InvalidInput, MissingDependency, RobotLoadError
from rfel_pin.loading import repo_robots_dir
from rfel_pin.simulation import Plant, paper_scenario, simulate

HAS_MUJOCO = importlib.util.find_spec("mujoco") is not None
needs_mujoco = pytest.mark.skipif(
    not HAS_MUJOCO, reason="mujoco is not installed (pip install 'rfel-pin[mujoco]')"
)

DT = 1e-3
ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "mujoco.md"


def _mujoco_plant(*args, **kwargs):
    from rfel_pin.simulation.mujoco_plant import MujocoPlant

    return MujocoPlant(*args, **kwargs)


@pytest.fixture(scope="module")
def arms():
    """Robot and trajectory per name: the paper's circle (two-link) and the default circle."""
    out = {}
    for name in ("twolink", "panda"):
        robot = load_robot(name)
        traj = CircleTrajectory.paper(robot) if name == "twolink" else CircleTrajectory(robot)
        out[name] = (robot, traj)
    return out


def track(robot, trajectory, engine, duration, substeps=None):
    """Joint positions ``(steps + 1, nq)`` and errors ``(steps + 1, nv)`` of RobustFEL
    (default gains) driving ``engine`` along ``trajectory`` from rest at ``q_d(0)``."""
    controller = RobustFEL(robot, dt=DT)
    n = int(round(duration / DT))
    q_d, v_d, a_d = trajectory.sample_many(np.arange(n + 1) * DT)
    q, v = q_d[0].copy(), np.zeros(robot.nv)
    substeps = substeps or engine.auto_substeps(q, DT)
    qs, errors = np.zeros((n + 1, robot.nq)), np.zeros((n + 1, robot.nv))
    for k in range(n + 1):
        tau = controller.step(k * DT, q, v, q_d[k], v_d[k], a_d[k])
        tau, clipped = engine.saturate(tau)
        controller.report_saturation(clipped)
        qs[k], errors[k] = q, pin.difference(robot.model, q, q_d[k])
        if k < n:
            q, v = engine.advance(q, v, tau, k * DT, DT, substeps)
    return qs, errors


def test_missing_mujoco_names_the_install_command(monkeypatch) -> None:
    """Without the mujoco package, importing the MuJoCo plant raises MissingDependency (an
    ImportError) whose message gives ``pip install 'rfel-pin[mujoco]'``."""
    monkeypatch.setitem(sys.modules, "mujoco", None)  # `import mujoco` raises ImportError
    for name in ("rfel_pin.simulation.mujoco_plant", "rfel_pin.simulation._mujoco_model"):
        monkeypatch.delitem(sys.modules, name, raising=False)
    with pytest.raises(MissingDependency, match=r"pip install 'rfel-pin\[mujoco\]'") as info:
        importlib.import_module("rfel_pin.simulation.mujoco_plant")
    assert isinstance(info.value, ImportError)


@needs_mujoco
@pytest.mark.parametrize("name", ["twolink", "panda"])
def test_ideal_scenario_same_trajectory(arms, name) -> None:
    """Ideal scenario, RobustFEL, 2 s, MuJoCo RK4 at the plant's step: the joint positions of
    the two engines differ by at most 1e-6 rad."""
    robot, traj = arms[name]
    q_pin, _ = track(robot, traj, Plant(robot), 2.0)
    q_mj, _ = track(robot, traj, _mujoco_plant(robot), 2.0)
    assert np.abs(q_pin - q_mj).max() <= 1e-6


@needs_mujoco
def test_true_parameters_and_payload_are_edited_into_the_model(arms) -> None:
    """A scenario's true arm (+-20 % body errors, 1 kg payload) in MuJoCo follows the
    Pinocchio plant of that arm within 1e-6 rad over 1 s, while MuJoCo's nominal arm is off
    by more than 1e-3 rad (so the comparison sees the edit)."""
    robot, traj = arms["panda"]
    true = Scenario(parameter_error=0.2, payload=1.0).true_robot(robot, seed=3)
    q_pin, _ = track(robot, traj, Plant(true), 1.0)
    q_mj, _ = track(robot, traj, _mujoco_plant(true), 1.0)
    q_nominal, _ = track(robot, traj, _mujoco_plant(robot), 1.0)
    assert np.abs(q_pin - q_mj).max() <= 1e-6
    assert np.abs(q_pin - q_nominal).max() > 1e-3


@needs_mujoco
@pytest.mark.parametrize("name", ["twolink", "panda"])
def test_viscous_friction_is_joint_damping(arms, name) -> None:
    """``F_v = 2 N m s/rad`` becomes MuJoCo's joint damping: the engines agree within
    1e-6 rad over 1 s (RK4 treats the damping explicitly, as the Pinocchio plant does)."""
    robot, traj = arms[name]
    q_pin, _ = track(robot, traj, Plant(robot, friction_v=2.0), 1.0)
    q_mj, _ = track(robot, traj, _mujoco_plant(robot, friction_v=2.0), 1.0)
    q_free, _ = track(robot, traj, Plant(robot), 1.0)
    assert np.abs(q_pin - q_mj).max() <= 1e-6
    assert np.abs(q_pin - q_free).max() > 1e-5  # the damping matters on this run


@needs_mujoco
def test_coulomb_friction_sticks_below_and_slides_above_f_c(arms) -> None:
    """Frictionloss is dry friction: at rest with gravity compensated, a net torque of half
    ``F_c = 1.5 N m`` on joint 1 moves it by less than 1e-3 rad in 0.3 s; three times
    ``F_c`` accelerates it at ``M^-1 (3 F_c - F_c)`` (within 5 % after 20 ms)."""
    robot, _ = arms["twolink"]
    f_c = 1.5
    q0 = np.array([0.3, 0.5])
    m_inv = np.linalg.inv(robot.mass_matrix(q0))
    plant = _mujoco_plant(robot, friction_c=[f_c, 0.0], torque_limit=None)
    for factor, steps in ((0.5, 300), (3.0, 20)):
        q, v = q0.copy(), np.zeros(2)
        for k in range(steps):
            tau = robot.gravity(q) + np.array([factor * f_c, 0.0])
            q, v = plant.advance(q, v, tau, k * DT, DT, 1)
        if factor < 1.0:
            assert abs(q[0] - q0[0]) < 1e-3
        else:
            expected = m_inv[0, 0] * (factor - 1.0) * f_c * steps * DT  # v = a t
            assert v[0] == pytest.approx(expected, rel=0.05)


@needs_mujoco
def test_disturbance_is_applied_and_converges_with_the_timestep(arms) -> None:
    """The paper's ``d(t)`` as applied forces: on the two-link arm the engines agree within
    1e-6 rad over 2 s; on the Panda (light wrist) the difference, from holding ``d`` at its
    Simpson mean over each MuJoCo step, shrinks like ``h^2`` (more than 10x for 4 steps per
    period)."""
    scenario = paper_scenario(friction=False, disturbance=True)
    robot, traj = arms["twolink"]
    d = scenario.plant(robot).disturbance
    q_pin, _ = track(robot, traj, Plant(robot, disturbance=d), 2.0)
    q_mj, _ = track(robot, traj, _mujoco_plant(robot, disturbance=d), 2.0)
    assert np.abs(q_pin - q_mj).max() <= 1e-6
    robot, traj = arms["panda"]
    d = scenario.plant(robot).disturbance
    q_pin, _ = track(robot, traj, Plant(robot, disturbance=d), 1.0)
    gaps = []
    for substeps in (1, 4):
        q_mj, _ = track(robot, traj, _mujoco_plant(robot, disturbance=d), 1.0, substeps)
        gaps.append(np.abs(q_pin - q_mj).max())
    assert gaps[1] < gaps[0] / 10.0


@needs_mujoco
def test_torque_limits_clip_as_the_pinocchio_plant(arms) -> None:
    """``saturate`` clips at the same limits (URDF efforts, explicit, none) and reports it;
    a new ``torque_limit`` is the one it clips at."""
    robot, _ = arms["panda"]
    rng = np.random.default_rng(0)
    for limit in (True, 5.0, None):
        ours, theirs = _mujoco_plant(robot, torque_limit=limit), Plant(robot, torque_limit=limit)
        for tau in (rng.normal(scale=60.0, size=7), np.zeros(7)):
            (a, clip_a), (b, clip_b) = ours.saturate(tau), theirs.saturate(tau)
            assert np.array_equal(a, b) and clip_a == clip_b
        assert ours.saturate(np.full(7, 1e3))[1] is (limit is not None)
    ours.torque_limit = np.full(7, 2.0)  # read by simulate, used by saturate
    assert np.array_equal(ours.saturate(np.full(7, 3.0))[0], np.full(7, 2.0))


@needs_mujoco
def test_joint_limits_stop_a_joint_only_when_asked(arms) -> None:
    """Pushed by 50 N m towards its limit (pi) for 0.5 s, the two-link elbow stays within
    0.02 rad of it with ``joint_limits=True`` and runs far past it by default."""
    robot, _ = arms["twolink"]
    upper = robot.upper_limit[1]
    for limits in (True, False):
        plant = _mujoco_plant(robot, joint_limits=limits, torque_limit=None)
        q, v = np.array([0.0, 3.0]), np.zeros(2)
        for k in range(500):
            q, v = plant.advance(q, v, np.array([0.0, 50.0]), k * DT, DT, 1)
        if limits:
            assert q[1] <= upper + 0.02
        else:
            assert q[1] > upper + 1.0


@needs_mujoco
def test_floor_contact_holds_the_falling_arm(arms) -> None:
    """Falling from horizontal with no torque, the two-link elbow ends 1.5 s later at the
    floor at z = -0.5 m (within the link radius 0.03 m and 1 cm of penetration); with no
    floor it falls below -0.9 m at some time."""
    robot, _ = arms["twolink"]
    elbow = robot.model.getJointId("joint2")
    for floor in (-0.5, None):
        plant = _mujoco_plant(robot, floor=floor, torque_limit=None)
        q, v, lowest = np.zeros(2), np.zeros(2), 0.0
        for k in range(1500):
            q, v = plant.advance(q, v, np.zeros(2), k * DT, DT, 1)
            pin.forwardKinematics(robot.model, robot.data, q)
            lowest = min(lowest, robot.data.oMi[elbow].translation[2])
        if floor is not None:
            assert floor - 0.04 <= lowest and robot.data.oMi[elbow].translation[2] < floor + 0.05
        else:
            assert lowest < -0.9


@needs_mujoco
def test_contact_options_set_the_collision_filter(arms) -> None:
    """Contacts are off by default (no geometry, contact disabled); ``floor`` alone makes
    the arm's geometries touch the floor only, ``self_collision`` each other too."""
    import mujoco

    robot, _ = arms["twolink"]
    assert (default := _mujoco_plant(robot).mj_model).ngeom == 0
    assert default.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    for self_collision in (False, True):
        m = _mujoco_plant(robot, floor=0.0, self_collision=self_collision).mj_model
        arm = [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0]
        assert arm and all(m.geom_contype[g] == 1 for g in arm)
        assert all(m.geom_conaffinity[g] == int(self_collision) for g in arm)


@needs_mujoco
def test_continuous_joints_map_to_angles() -> None:
    """Kinova (three continuous joints, ``(cos, sin)`` in Pinocchio, an angle in MuJoCo):
    the engines agree within 1e-6 over 0.5 s and the configurations stay on the circle."""
    robot = load_robot("kinova")
    traj = CircleTrajectory(robot)
    q_pin, _ = track(robot, traj, Plant(robot), 0.5)
    q_mj, _ = track(robot, traj, _mujoco_plant(robot), 0.5)
    assert robot.nq > robot.nv
    assert np.abs(q_pin - q_mj).max() <= 1e-6
    for j in range(1, robot.model.njoints):
        joint = robot.model.joints[j]
        if joint.nq == 2:
            cos, sin = q_mj[:, joint.idx_q], q_mj[:, joint.idx_q + 1]
            assert np.abs(cos**2 + sin**2 - 1.0).max() < 1e-12


@needs_mujoco
def test_joints_are_mapped_by_name_on_a_tree(data_dir) -> None:
    """On a tree whose joint order differs between the engines (tests/data/tree_joints.urdf,
    with a continuous and a prismatic joint), the same open-loop torques give the same
    motion within 1e-9 over 0.3 s (the motion itself is > 0.05)."""
    robot = load_robot(data_dir / "tree_joints.urdf")
    pinocchio, plant = Plant(robot), _mujoco_plant(robot)
    assert robot.joint_names == ["left_1", "left_2", "right_1", "right_2"]
    assert not plant._joints.identity
    q0 = robot.random_configuration(np.random.default_rng(5))
    (q1, v1), (q2, v2) = (q0, np.zeros(4)), (q0, np.zeros(4))
    for k in range(300):
        tau = np.sin(0.01 * k + np.arange(4.0))  # a different torque on each joint
        q1, v1 = pinocchio.advance(q1, v1, tau, k * DT, DT, 1)
        q2, v2 = plant.advance(q2, v2, tau, k * DT, DT, 1)
    assert np.abs(q1 - q2).max() <= 1e-9 and np.abs(v1 - v2).max() <= 1e-9
    assert np.abs(q1 - q0).max() > 0.05


@needs_mujoco
def test_a_urdf_that_is_not_the_robots_is_refused(arms, tmp_path) -> None:
    """Another arm's URDF (its extra joint is welded, as a locked one, so the kinematics
    differ), or the two-link URDF with a moved elbow, raises RobotLoadError."""
    robot, _ = arms["twolink"]
    with pytest.raises(RobotLoadError, match="is this the robot's URDF"):
        _mujoco_plant(robot, urdf=repo_robots_dir() / "threelink.urdf")
    text = (repo_robots_dir() / "twolink.urdf").read_text()
    moved = tmp_path / "moved.urdf"
    elbow = '<origin xyz="1.0 0 0" rpy="0 0 0"/>\n    <axis'
    moved.write_text(text.replace(elbow, elbow.replace("1.0", "0.9")))
    with pytest.raises(RobotLoadError, match="kinematics"):
        _mujoco_plant(robot, urdf=moved)


@needs_mujoco
def test_missing_collision_meshes_are_skipped_with_a_warning(arms, tmp_path) -> None:
    """A collision mesh that does not exist: no warning without contacts; with a floor, a
    RuntimeWarning names it and the model compiles without it."""
    robot, _ = arms["twolink"]
    text = (repo_robots_dir() / "twolink.urdf").read_text()
    mesh = '<geometry><mesh filename="package://nowhere/meshes/link2.stl"/></geometry>'
    cylinder = '<collision>\n      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>\n      '
    path = tmp_path / "twolink.urdf"
    path.write_text(
        text.replace(
            cylinder + '<geometry><cylinder radius="0.03" length="1.0"/></geometry>',
            cylinder + mesh,
        )
    )
    assert path.read_text().count("nowhere") == 2
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _mujoco_plant(robot, urdf=path)
    with pytest.warns(RuntimeWarning, match="link2.stl"):
        plant = _mujoco_plant(robot, urdf=path, floor=-2.0)
    assert len(plant.skipped_meshes) == 2 and plant.mj_model.ngeom == 1  # the floor


#: One bad argument each (the shared ones are checked by Plant's code).
BAD_ARGUMENTS = [
    {"integrator": "RK5"}, {"integrator": ["RK4"]}, {"timestep": 0.0}, {"timestep": -1e-3},
    {"friction_v": -1.0}, {"friction_c": [1.0, 2.0, 3.0]}, {"torque_limit": 0.0},
    {"disturbance": "paper"}, {"floor": float("nan")}, {"floor": True}
]  # fmt: skip


@needs_mujoco
@pytest.mark.parametrize("kwargs", BAD_ARGUMENTS)
def test_bad_arguments_raise_invalid_input(arms, kwargs) -> None:
    """Each bad argument raises InvalidInput (a ValueError) before MuJoCo is involved."""
    robot, _ = arms["twolink"]
    with pytest.raises(InvalidInput):
        _mujoco_plant(robot, **kwargs)


@needs_mujoco
def test_it_is_an_engine_with_auto_substeps_from_the_damping(arms) -> None:
    """MujocoPlant satisfies the Engine protocol; ``auto_substeps`` is the fewest RK4 steps
    with ``h lambda_max(M^-1 F_v) <= 1`` (the Coulomb friction adds none), at least
    ``dt / timestep``, and 1 for ``implicitfast`` (implicit damping)."""
    from rfel_pin.simulation.devices import Engine

    robot, _ = arms["panda"]
    q = robot.neutral()
    f_v = 50.0
    rate = np.linalg.eigvals(np.linalg.inv(robot.mass_matrix(q)) * f_v).real.max()
    plant = _mujoco_plant(robot, friction_v=f_v, friction_c=1.5)
    steps = plant.auto_substeps(q, DT)
    assert isinstance(plant, Engine)
    assert DT / steps * rate <= 1.0 < DT / (steps - 1) * rate
    assert _mujoco_plant(robot, friction_c=1.5).auto_substeps(q, DT) == 1
    assert _mujoco_plant(robot, timestep=2.5e-4).auto_substeps(q, DT) == 4
    implicit = _mujoco_plant(robot, friction_v=f_v, integrator="implicitfast")
    assert implicit.auto_substeps(q, DT) == 1


@needs_mujoco
def test_a_robot_without_a_urdf_needs_one(arms) -> None:
    """A Robot wrapped around a Pinocchio model (no file behind it) raises RobotFileNotFound
    naming the ``urdf`` argument; given its URDF, it builds."""
    from rfel_pin import Robot
    from rfel_pin.exceptions import RobotFileNotFound

    robot, _ = arms["twolink"]
    bare = Robot(robot.model.copy(), ee_frame=robot.ee_frame, name="mine")
    with pytest.raises(RobotFileNotFound, match="urdf="):
        _mujoco_plant(bare)
    assert _mujoco_plant(bare, urdf=repo_robots_dir() / "twolink.urdf").mj_model.nv == 2


@needs_mujoco
def test_not_a_robot_is_refused() -> None:
    """A robot name instead of a Robot raises InvalidInput."""
    with pytest.raises(InvalidInput, match="rfel_pin.Robot"):
        _mujoco_plant("twolink")


@needs_mujoco
def test_a_nan_torque_gives_a_nan_state_not_a_reset(arms, tmp_path, monkeypatch) -> None:
    """MuJoCo's automatic reset is off: a NaN torque makes the state NaN (as in the Pinocchio
    plant), which the simulator reports as a divergence, instead of a silent jump home.  (On
    the unchecked ``_advance`` that simulate calls: the public ``advance`` refuses a NaN.)"""
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its warning to MUJOCO_LOG.TXT in the cwd
    robot, _ = arms["twolink"]
    plant = _mujoco_plant(robot, torque_limit=None)
    q, v = plant._advance(np.array([0.3, 0.2]), np.zeros(2), np.array([np.nan, 0.0]), 0.0, DT, 1)
    assert not np.isfinite(v).all()


@needs_mujoco
def test_runs_repeat_exactly_and_copies_run_alike(arms) -> None:
    """With Coulomb friction (a constraint solved at every step, warm-started from the last
    one), a second run of the same plant, a deep copy and a pickled copy (a sweep's worker)
    give bit-identical trajectories."""
    robot, traj = arms["twolink"]
    plant = _mujoco_plant(robot, friction_v=2.0, friction_c=1.5)
    first, _ = track(robot, traj, plant, 0.3)
    again, _ = track(robot, traj, plant, 0.3)
    copied, _ = track(robot, traj, copy.deepcopy(plant), 0.3)
    pickled, _ = track(robot, traj, pickle.loads(pickle.dumps(plant)), 0.3)
    assert np.array_equal(first, again) and np.array_equal(first, copied)
    assert np.array_equal(first, pickled)


@needs_mujoco
@pytest.mark.slow
@pytest.mark.parametrize("name", ["twolink", "panda"])
def test_last_period_rms_agrees_to_three_digits_over_10s(arms, name) -> None:
    """Ideal scenario, 10 s: the RMS tracking error over the last period is the same to 3
    significant digits in both engines."""
    robot, traj = arms[name]
    last = int(round(traj.period / DT))
    rms = []
    for engine in (Plant(robot), _mujoco_plant(robot)):
        _, errors = track(robot, traj, engine, 10.0)
        rms.append(float(np.sqrt(np.mean(errors[-last:] ** 2))))
    assert f"{rms[0]:.3g}" == f"{rms[1]:.3g}"


@needs_mujoco
@pytest.mark.skipif(
    "engine" not in inspect.signature(simulate).parameters,
    reason="simulate has no engine keyword yet (enabled when engine='mujoco' is merged)",
)
def test_simulate_with_the_mujoco_engine(arms) -> None:
    """``simulate(..., engine="mujoco")`` completes and tracks as the Pinocchio engine does
    (positions within 1e-6 rad over 1 s, the ideal scenario)."""
    robot, traj = arms["twolink"]
    scenario = Scenario(duration=1.0)
    runs = {}
    for engine in ("pinocchio", "mujoco"):
        controller = RobustFEL(robot, dt=scenario.dt)
        runs[engine] = simulate(robot, controller, traj, scenario=scenario, engine=engine)
    assert runs["mujoco"].status == "completed"
    assert np.abs(runs["mujoco"].q - runs["pinocchio"].q).max() <= 1e-6


@needs_mujoco
def test_the_docs_example_runs_and_tracks(capsys) -> None:
    """The Python block of docs/mujoco.md runs as printed (the paper scenario in MuJoCo on
    the Panda) and prints a joint error after 1 s below half of PD's in the same loop (the
    block with ``PD`` in place of ``RobustFEL``; 0.039 against 0.123 rad)."""
    code = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)[0]
    built = "RobustFEL(robot, dt=1e-3, loop=Loop.exact())"
    assert built in code
    errors = []
    pd = built.replace("RobustFEL", "__import__('rfel_pin').PD")
    for block in (code, code.replace(built, pd)):
        exec(compile(block, "docs/mujoco.md", "exec"), {})
        out = capsys.readouterr().out
        errors.append(float(re.search(r"after 1 s: ([0-9.]+) rad", out).group(1)))
    print(f"joint error after 1 s: RobustFEL {errors[0]:.4f} rad, PD {errors[1]:.4f} rad")
    assert 0.0 < errors[0] < errors[1] / 2


def _doc_rows() -> dict[str, list[str]]:
    """The equivalence table of docs/mujoco.md: row label -> its three printed numbers."""
    rows = {}
    for line in DOC.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and cells[0].startswith(("twolink ", "panda ")):
            rows[cells[0]] = cells[1:]
    return rows


@needs_mujoco
@pytest.mark.slow
def test_docs_equivalence_table_is_a_fresh_run() -> None:
    """A fresh run of ``benchmarks/mujoco_equivalence.py``'s 2 s cases prints the figures of
    docs/mujoco.md (3 digits for the differences, 4 for the RMS errors; differences at
    rounding level, below 1e-12 rad, need only stay there)."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        equivalence = importlib.import_module("mujoco_equivalence")
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    import mujoco

    made_with = re.search(r"\(mujoco ([0-9.]+),", DOC.read_text()).group(1)
    if mujoco.__version__ != made_with:
        pytest.skip(f"the table was made with mujoco {made_with}; this is {mujoco.__version__}")
    doc = _doc_rows()
    fresh = equivalence.cases(long=False)
    assert set(fresh) <= set(doc) and len(fresh) == 10
    for label, result in fresh.items():
        max_dq, rms_pin, rms_mj = doc[label]
        if float(max_dq) < 1e-12:
            assert result["max_dq"] < 1e-12, label
        else:
            assert f"{result['max_dq']:.3g}" == max_dq, label
        assert (f"{result['rms_pin']:.4g}", f"{result['rms_mj']:.4g}") == (rms_pin, rms_mj), label


@needs_mujoco
def test_with_coulomb_friction_the_mujoco_engine_is_much_faster_on_the_panda(arms) -> None:
    """docs/mujoco.md, section 3: with the paper's friction (F_v = 2, F_c = 1.5) on the
    Panda, 100 control periods of MuJoCo take less than a fifth of the Pinocchio plant's
    (26x measured; best of 3 interleaved rounds, as the machine is shared)."""
    robot, _ = arms["panda"]
    q0 = robot.neutral()
    tau = robot.gravity(q0)
    best = {}
    for _ in range(3):
        for engine in (
            Plant(robot, friction_v=2.0, friction_c=1.5),
            _mujoco_plant(robot, friction_v=2.0, friction_c=1.5),
        ):
            q, v, substeps = q0, np.zeros(7), engine.auto_substeps(q0, DT)
            start = time.perf_counter()
            for k in range(100):
                q, v = engine.advance(q, v, tau, k * DT, DT, substeps)
            wall = time.perf_counter() - start
            name = type(engine).__name__
            best[name] = min(best.get(name, wall), wall)
    assert best["MujocoPlant"] * 5.0 < best["Plant"]


@needs_mujoco
def test_a_one_joint_pendulum_runs_in_mujoco_as_in_pinocchio(tmp_path) -> None:
    """On a 1-DOF pendulum (Pinocchio's joint Jacobian is (6,) there, not (6, 1)) the MuJoCo
    plant builds, from ``Scenario(engine="mujoco").plant`` too, and ``simulate(...,
    engine="mujoco")`` of RobustFEL on a joint sinusoid for 1 s gives the Pinocchio plant's
    trajectory to 1e-12, nominal and with viscous friction, +-20 % bodies and a payload."""
    import urdf_models as um

    from rfel_pin import JointTrajectory
    from rfel_pin.simulation.mujoco_plant import MujocoPlant

    robot = load_robot(um.write(tmp_path / "pendulum.urdf", um.pendulum()))
    assert robot.nv == 1
    plant = Scenario(engine="mujoco").plant(robot, 0)
    assert isinstance(plant, MujocoPlant) and plant.mj_model.nv == 1
    traj = JointTrajectory.sinusoid(robot, amplitude=0.5, frequency=0.5)
    perturbed = dict(friction_v=0.1, parameter_error=0.2, payload=0.3)
    q = {}
    for label, scenario in (
        ("nominal", Scenario(duration=1.0)),
        ("perturbed", Scenario(duration=1.0, **perturbed)),
    ):
        runs = {}
        for engine in ("pinocchio", "mujoco"):
            controller = RobustFEL(robot, dt=scenario.dt)
            runs[engine] = simulate(robot, controller, traj, scenario=scenario, engine=engine)
            assert runs[engine].status == "completed"
        assert np.abs(runs["mujoco"].q - runs["pinocchio"].q).max() <= 1e-12
        assert np.abs(runs["mujoco"].v - runs["pinocchio"].v).max() <= 1e-12
        assert np.abs(runs["mujoco"].e[-200:]).max() < 1e-3  # it tracks [rad]
        q[label] = runs["mujoco"].q
    # the perturbation reached the MuJoCo model (else agreeing would be trivial)
    assert np.abs(q["perturbed"] - q["nominal"]).max() > 1e-5
