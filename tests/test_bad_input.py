"""The catalogue of bad inputs: every public entry point rejects them with a typed error.

Each case calls one public function with one bad argument and checks three things: the
exception is the stated :mod:`rfel_pin.exceptions` class (so also its built-in base), and the
message names the input and says what would be valid (``"K_D"`` and ``"positive"``), never a
bare NumPy or Pinocchio traceback.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from rfel_pin import Robot, load_robot
from rfel_pin.controllers import FEL, PD, AdaptiveFEL, RobustFEL, make_controller
from rfel_pin.controllers.parts import BoundLeak
from rfel_pin.exceptions import (
    FloatingBaseError,
    FrameNotFound,
    InvalidGain,
    InvalidInput,
    JointNotFound,
    NonFiniteInput,
    RfelError,
    RobotFileNotFound,
    RobotLoadError,
    ShapeError,
    UnknownName,
    UnknownRobot,
    UnreachableTrajectory,
)
from rfel_pin.simulation import (
    Plant,
    Scenario,
    SimulationResult,
    Sinusoids,
    simulate,
)
from rfel_pin.trajectories import CircleTrajectory, JointTrajectory

MALFORMED_URDF = "<robot name='broken'><link name='a'></robot>"

FLOATING_URDF = """<robot name='flyer'>
  <link name='world'/>
  <link name='body'>
    <inertial><mass value='1'/>
      <inertia ixx='1' iyy='1' izz='1' ixy='0' ixz='0' iyz='0'/></inertial>
  </link>
  <joint name='free' type='floating'><parent link='world'/><child link='body'/></joint>
</robot>"""


@pytest.fixture(scope="module")
def ctx(
    cached_robot: Callable[[str], Any], tmp_path_factory: pytest.TempPathFactory
) -> SimpleNamespace:
    """Two arms, a trajectory, controllers, a short result and a folder of broken files."""
    folder = tmp_path_factory.mktemp("bad_input")
    (folder / "malformed.urdf").write_text(MALFORMED_URDF)
    (folder / "floating.urdf").write_text(FLOATING_URDF)
    (folder / "garbage.npz").write_bytes(b"this is not a zip file")
    (folder / "taken.npz").mkdir()
    arm = cached_robot("twolink")
    other = cached_robot("threelink")
    trajectory = CircleTrajectory.paper(arm)
    pd = PD(arm, dt=1e-3)
    return SimpleNamespace(
        arm=arm,
        other=other,
        folder=folder,
        trajectory=trajectory,
        other_trajectory=CircleTrajectory(other),
        robust=RobustFEL(arm, dt=1e-3),
        pd=pd,
        other_pd=PD(other, dt=1e-3),
        result=simulate(arm, pd, trajectory, 0.01),
        z=np.zeros(2),
    )


@dataclass(frozen=True)
class Case:
    """One bad call, the exception it must raise and words its message must contain."""

    id: str
    call: Callable[[SimpleNamespace], Any]
    error: type[RfelError]
    words: tuple[str, ...]


def _step(c: SimpleNamespace, **bad: Any) -> Any:
    args = {"t": 0.0, "q": c.z, "v": c.z, "q_d": c.z, "v_d": c.z, "a_d": c.z, **bad}
    return c.robust.step(**args)


def _sim(c: SimpleNamespace, **kw: Any) -> Any:
    args: dict[str, Any] = {
        "robot": c.arm,
        "controller": c.pd,
        "trajectory": c.trajectory,
        "duration": 0.01,
    }
    args.update(kw)
    return simulate(**args)


CASES = [
    # ---------------------------------------------------------------- loading robots
    Case("load-unknown-name", lambda c: load_robot("nosuch"), UnknownRobot,
         ("'nosuch'", "twolink", "panda", ".urdf")),
    Case("load-not-a-name", lambda c: load_robot(3), UnknownRobot, ("3", "twolink")),  # type: ignore[arg-type]
    Case("load-missing-path", lambda c: load_robot("/no/such/arm.urdf"), RobotFileNotFound,
         ("/no/such/arm.urdf", "does not exist")),
    Case("load-malformed-urdf", lambda c: load_robot(c.folder / "malformed.urdf"),
         RobotLoadError, ("malformed.urdf", "could not parse", "valid URDF")),
    Case("load-floating-base", lambda c: load_robot(c.folder / "floating.urdf"),
         FloatingBaseError, ("floating base", "'free'", "fixed")),
    Case("load-unknown-ee-frame", lambda c: load_robot("twolink", ee_frame="hand"),
         FrameNotFound, ("'hand'", "valid frame names", "tip")),
    Case("load-ee-frame-not-str", lambda c: load_robot("twolink", ee_frame=3), InvalidInput,  # type: ignore[arg-type]
         ("ee_frame", "str")),
    Case("load-unknown-locked-joint",
         lambda c: load_robot("twolink", locked_joints=["elbow"]), JointNotFound,
         ("'elbow'", "valid joint names", "joint1")),
    Case("load-locked-joints-as-str", lambda c: load_robot("twolink", locked_joints="joint1"),
         InvalidInput, ("locked_joints", "list", "['joint1']")),
    # ---------------------------------------------------------------- Robot methods
    Case("robot-q-wrong-shape", lambda c: c.arm.mass_matrix([0.0, 0.0, 0.0]), ShapeError,
         ("q", "(2,)", "(3,)")),
    Case("robot-v-nan", lambda c: c.arm.rnea(c.z, [math.nan, 0.0], c.z), NonFiniteInput,
         ("v", "finite", "entry 0")),
    Case("robot-a-wrong-shape", lambda c: c.arm.rnea(c.z, c.z, [0.0]), ShapeError,
         ("a", "(2,)")),
    Case("robot-q-not-numeric", lambda c: c.arm.gravity(["a", "b"]), InvalidInput,
         ("q", "numeric")),
    Case("robot-tau-inf", lambda c: c.arm.aba(c.z, c.z, [math.inf, 0.0]), NonFiniteInput,
         ("tau", "finite")),
    Case("robot-ee-q-wrong-shape", lambda c: c.arm.ee_position(np.zeros(7)), ShapeError,
         ("q", "(2,)")),
    Case("robot-negative-payload", lambda c: c.arm.with_payload(-1.0), InvalidInput,
         ("payload mass", "non-negative")),
    Case("robot-unknown-frame", lambda c: c.arm.frame_id("hand"), FrameNotFound,
         ("'hand'", "tip")),
    Case("robot-ee-frame-not-str", lambda c: Robot(c.arm.model, ee_frame=3), FrameNotFound,  # type: ignore[arg-type]
         ("3", "tip")),
    # ---------------------------------------------------------------- controller gains
    Case("ctrl-dt-zero", lambda c: PD(c.arm, dt=0.0), InvalidInput, ("dt", "positive")),
    Case("ctrl-dt-negative", lambda c: RobustFEL(c.arm, dt=-1e-3), InvalidInput,
         ("dt", "positive")),
    Case("ctrl-dt-nan", lambda c: PD(c.arm, dt=math.nan), NonFiniteInput, ("dt", "finite")),
    Case("ctrl-dt-bool", lambda c: PD(c.arm, dt=True), InvalidInput, ("dt", "number")),
    Case("ctrl-robot-not-robot", lambda c: PD("twolink", dt=1e-3), InvalidInput,  # type: ignore[arg-type]
         ("robot", "Robot")),
    Case("gain-K_D-negative", lambda c: RobustFEL(c.arm, dt=1e-3, K_D=-1.0), InvalidGain,
         ("K_D", "positive")),
    Case("gain-K_D-zero", lambda c: RobustFEL(c.arm, dt=1e-3, K_D=0.0), InvalidGain,
         ("K_D", "positive")),
    Case("gain-K_D-not-pd", lambda c: RobustFEL(c.arm, dt=1e-3, K_D=[[1.0, 2.0], [2.0, 1.0]]),
         InvalidGain, ("K_D", "positive definite", "eigenvalue")),
    Case("gain-K_D-wrong-shape", lambda c: RobustFEL(c.arm, dt=1e-3, K_D=[1.0, 2.0, 3.0]),
         InvalidGain, ("K_D", "length 2", "2x2")),
    Case("gain-Lambda-negative", lambda c: RobustFEL(c.arm, dt=1e-3, Lambda=-5.0),
         InvalidGain, ("Lambda", "positive")),
    Case("gain-Gamma-negative", lambda c: RobustFEL(c.arm, dt=1e-3, Gamma=-1.0), InvalidGain,
         ("Gamma", "positive")),
    Case("gain-Gamma-wrong-shape", lambda c: RobustFEL(c.arm, dt=1e-3, Gamma=np.eye(3)),
         InvalidGain, ("Gamma", "24x24")),
    Case("gain-Gamma-not-numeric", lambda c: RobustFEL(c.arm, dt=1e-3, Gamma="big"),
         InvalidGain, ("Gamma", "positive")),
    Case("gain-gamma-zero", lambda c: RobustFEL(c.arm, dt=1e-3, gamma=0.0), InvalidGain,
         ("gamma", "positive")),
    Case("gain-alpha-negative", lambda c: RobustFEL(c.arm, dt=1e-3, alpha=-0.5), InvalidGain,
         ("alpha", "positive")),
    Case("gain-Phi0-zero", lambda c: RobustFEL(c.arm, dt=1e-3, Phi0=0.0), InvalidGain,
         ("Phi0", "positive")),
    Case("part-sigma-negative", lambda c: BoundLeak(sigma=-0.01), InvalidInput,
         ("BoundLeak sigma", "positive")),
    Case("part-not-a-part", lambda c: RobustFEL(c.arm, dt=1e-3, parts=["NoiseBand"]),
         InvalidInput, ("parts", "Part")),
    Case("gain-sigma_theta-negative", lambda c: AdaptiveFEL(c.arm, dt=1e-3, sigma_theta=-1.0),
         InvalidGain, ("sigma_theta", "non-negative")),
    Case("gain-a0-negative", lambda c: RobustFEL(c.arm, dt=1e-3, a0=[-1.0, 0.0, 0.0]),
         InvalidInput, ("a0", ">= 0")),
    Case("gain-K_p-nan", lambda c: PD(c.arm, dt=1e-3, K_p=math.nan), InvalidGain,
         ("K_p", "finite")),
    Case("gain-K_v-wrong-shape", lambda c: PD(c.arm, dt=1e-3, K_v=np.ones((3, 3))),
         InvalidGain, ("K_v", "2x2")),
    Case("gain-eta-negative", lambda c: FEL(c.arm, dt=1e-3, eta=-1.0), InvalidGain,
         ("eta", "positive")),
    Case("basis-unknown-name", lambda c: RobustFEL(c.arm, dt=1e-3, basis="neural"),
         UnknownName, ("'neural'", "pinocchio", "table1")),
    Case("basis-table1-wrong-arm", lambda c: RobustFEL(c.other, dt=1e-3, basis="table1"),
         InvalidInput, ("Table1Basis", "nv = 2", "PinocchioBasis")),
    Case("theta0-wrong-length", lambda c: RobustFEL(c.arm, dt=1e-3, theta0=[1.0, 2.0]),
         ShapeError, ("theta0", "(24,)")),
    Case("theta0-unknown-name", lambda c: RobustFEL(c.arm, dt=1e-3, theta0="nomnal"),
         InvalidInput, ("theta0", "'nominal'", "'zero'")),
    Case("controller-unknown-name", lambda c: make_controller("mpc", c.arm, dt=1e-3),
         UnknownName, ("'mpc'", "pd", "robust_fel")),
    Case("controller-unknown-option", lambda c: make_controller("pd", c.arm, dt=1e-3, Kp=1),
         UnknownName, ("'Kp'", "K_p", "K_v")),
    # ---------------------------------------------------------------- Controller.step
    Case("step-q-wrong-shape", lambda c: _step(c, q=np.zeros(3)), ShapeError,
         ("q", "(2,)")),
    Case("step-v-nan", lambda c: _step(c, v=np.array([0.0, math.nan])), NonFiniteInput,
         ("v", "finite", "entry 1")),
    Case("step-a_d-wrong-shape", lambda c: _step(c, a_d=[0.0]), ShapeError, ("a_d", "(2,)")),
    Case("step-q_d-list-inf", lambda c: _step(c, q_d=[math.inf, 0.0]), NonFiniteInput,
         ("q_d", "finite")),
    Case("step-t-inf", lambda c: _step(c, t=math.inf), NonFiniteInput, ("t", "finite")),
    Case("step-t-not-number", lambda c: _step(c, t="now"), InvalidInput, ("t", "number")),
    # ---------------------------------------------------------------- simulate
    Case("sim-duration-zero", lambda c: _sim(c, duration=0.0), InvalidInput,
         ("duration", "positive")),
    Case("sim-duration-negative", lambda c: _sim(c, duration=-1.0), InvalidInput,
         ("duration", "positive")),
    Case("sim-duration-nan", lambda c: _sim(c, duration=math.nan), NonFiniteInput,
         ("duration", "finite")),
    Case("sim-duration-below-dt", lambda c: _sim(c, duration=1e-5), InvalidInput,
         ("duration", "control period", "0.001")),
    Case("sim-on-divergence-unknown", lambda c: _sim(c, on_divergence="ignore"),
         InvalidInput, ("on_divergence", "'raise'", "'stop'", "'ignore'")),
    Case("sim-record-every-zero", lambda c: _sim(c, record_every=0), InvalidInput,
         ("record_every", "integer >= 1")),
    Case("sim-record-every-float", lambda c: _sim(c, record_every=2.5), InvalidInput,
         ("record_every", "integer >= 1")),
    Case("sim-substeps-zero", lambda c: _sim(c, substeps=0), InvalidInput,
         ("substeps", "integer >= 1")),
    Case("sim-seed-negative", lambda c: _sim(c, seed=-1), InvalidInput,
         ("seed", "integer >= 0")),
    Case("sim-controller-other-robot", lambda c: _sim(c, controller=c.other_pd), InvalidInput,
         ("controller", "'threelink'", "'twolink'")),
    Case("sim-plant-other-robot", lambda c: _sim(c, plant=Plant(c.other)), InvalidInput,
         ("plant", "'threelink'", "'twolink'")),
    Case("sim-trajectory-other-robot", lambda c: _sim(c, trajectory=c.other_trajectory),
         InvalidInput, ("trajectory", "'threelink'", "nq=2")),
    Case("sim-trajectory-no-sample", lambda c: _sim(c, trajectory=[0.0, 1.0]), InvalidInput,
         ("trajectory", "sample(t)")),
    Case("sim-trajectory-bad-sample",
         lambda c: _sim(c, trajectory=SimpleNamespace(sample=lambda t: (c.z, c.z, [0.0]))),
         ShapeError, ("a_d", "(2,)")),
    Case("sim-q0-wrong-shape", lambda c: _sim(c, q0=[0.0, 0.0, 0.0]), ShapeError,
         ("q0", "(2,)")),
    Case("sim-v0-nan", lambda c: _sim(c, v0=[math.nan, 0.0]), NonFiniteInput,
         ("v0", "finite")),
    Case("sim-observer-without-methods", lambda c: _sim(c, observers=[object()]), InvalidInput,
         ("observer", "on_start", "on_step", "on_end")),
    Case("sim-progress-not-callable", lambda c: _sim(c, progress=0.5), InvalidInput,
         ("progress", "callable")),
    Case("sim-lyapunov-without-one", lambda c: _sim(c, lyapunov=True), InvalidInput,
         ("lyapunov", "RobustFEL", "PD")),
    Case("sim-no-duration", lambda c: _sim(c, duration=None), InvalidInput,
         ("duration", "scenario")),
    # ---------------------------------------------------------------- Scenario and Plant
    Case("scenario-unknown-disturbance", lambda c: Scenario(disturbance="wind"), UnknownName,
         ("'wind'", "none", "paper", "relative")),
    Case("scenario-negative-friction", lambda c: Scenario(friction_v=-1.0), InvalidInput,
         ("friction_v", ">= 0")),
    Case("scenario-negative-coulomb", lambda c: Scenario(friction_c=[0.5, -0.5]),
         InvalidInput, ("friction_c", ">= 0")),
    Case("scenario-dt-zero", lambda c: Scenario(dt=0.0), InvalidInput, ("dt", "positive")),
    Case("scenario-parameter-error-too-big", lambda c: Scenario(parameter_error=1.5),
         InvalidInput, ("parameter_error", "[0, 1)")),
    Case("scenario-negative-payload", lambda c: Scenario(payload=-0.5), InvalidInput,
         ("payload", "non-negative")),
    Case("scenario-nan-disturbance-scale", lambda c: Scenario(disturbance_scale=math.nan),
         NonFiniteInput, ("disturbance_scale", "finite")),
    Case("scenario-unknown-field", lambda c: Scenario().with_(frction_v=1.0), UnknownName,
         ("'frction_v'", "friction_v")),
    Case("scenario-friction-wrong-length",
         lambda c: Scenario(friction_v=[1.0, 1.0, 1.0]).plant(c.arm), ShapeError,
         ("friction_v", "2 entries")),
    Case("plant-negative-friction", lambda c: Plant(c.arm, friction_c=-1.0), InvalidInput,
         ("friction_c", ">= 0")),
    Case("plant-zero-torque-limit", lambda c: Plant(c.arm, torque_limit=[0.0, 10.0]),
         InvalidInput, ("torque_limit", "> 0")),
    Case("plant-disturbance-not-callable", lambda c: Plant(c.arm, disturbance=[1.0, 2.0]),  # type: ignore[arg-type]
         InvalidInput, ("disturbance", "callable")),
    Case("plant-disturbance-wrong-shape",
         lambda c: Plant(c.arm, disturbance=lambda t: np.zeros(3)), ShapeError,
         ("disturbance(0.0)", "(2,)")),
    Case("disturbance-nan-amplitude", lambda c: Sinusoids([math.nan, 1.0], 3.0),
         NonFiniteInput, ("amplitude", "finite")),
    # ---------------------------------------------------------------- trajectories
    Case("circle-radius-zero", lambda c: CircleTrajectory(c.arm, radius=0.0), InvalidInput,
         ("radius", "positive")),
    Case("circle-radius-negative", lambda c: CircleTrajectory(c.arm, radius=-0.1),
         InvalidInput, ("radius", "positive")),
    Case("circle-period-zero", lambda c: CircleTrajectory(c.arm, period=0.0), InvalidInput,
         ("period", "positive")),
    Case("circle-period-negative", lambda c: CircleTrajectory(c.arm, period=-2.0),
         InvalidInput, ("period", "positive")),
    Case("circle-unreachable",
         lambda c: CircleTrajectory(c.arm, center=(2.5, 0.0, 0.0), radius=0.2),
         UnreachableTrajectory, ("reach", "'twolink'", "2 m")),
    Case("circle-out-of-plane",
         lambda c: CircleTrajectory(c.arm, center=(1.0, 0.0, 0.4), normal=(0.0, 0.0, 1.0)),
         UnreachableTrajectory, ("plane", "normal")),
    Case("circle-q-start-wrong-shape", lambda c: CircleTrajectory(c.arm, q_start=np.zeros(3)),
         ShapeError, ("q_start", "(2,)")),
    Case("trajectory-sample-nan", lambda c: c.trajectory.sample(math.nan), NonFiniteInput,
         ("t", "finite")),
    Case("joint-trajectory-wrong-shape",
         lambda c: JointTrajectory(c.arm, lambda t: np.zeros(3)), ShapeError,
         ("q_fn", "(2,)")),
    # ---------------------------------------------------------------- result files
    Case("save-bad-suffix", lambda c: c.result.save(c.folder / "run.txt"), InvalidInput,
         ("run.txt", ".npz", ".csv")),
    Case("save-missing-folder", lambda c: c.result.save(c.folder / "missing" / "run.npz"),
         InvalidInput, ("missing", "does not exist")),
    Case("save-onto-folder", lambda c: c.result.save(c.folder / "taken.npz"), InvalidInput,
         ("taken.npz", "is a folder")),
    Case("load-folder", lambda c: SimulationResult.load(c.folder), InvalidInput,
         (".npz", "a folder")),
    Case("load-missing-file", lambda c: SimulationResult.load(c.folder / "none.npz"),
         InvalidInput, ("none.npz", "missing")),
    Case("load-not-a-result", lambda c: SimulationResult.load(c.folder / "garbage.npz"),
         InvalidInput, ("garbage.npz", "not a result")),
]  # fmt: skip


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_is_rejected_with_a_precise_message(case: Case, ctx: SimpleNamespace) -> None:
    """The bad input raises the stated rfel_pin error whose message names it and what is valid."""
    with pytest.raises(case.error) as info:
        case.call(ctx)
    assert isinstance(info.value, RfelError)
    message = str(info.value)
    missing = [w for w in case.words if w not in message]
    assert not missing, f"message lacks {missing}: {message}"


def test_catalogue_is_large_and_ids_are_unique() -> None:
    """At least 30 cases, each with its own id."""
    ids = [c.id for c in CASES]
    assert len(ids) >= 30
    assert len(set(ids)) == len(ids)


def test_saving_into_a_missing_folder_writes_nothing(ctx: SimpleNamespace) -> None:
    """A refused save leaves neither the file nor a temporary file, and creates no folder."""
    target = ctx.folder / "missing" / "run.npz"
    with pytest.raises(InvalidInput):
        ctx.result.save(target)
    assert not target.parent.exists()
    before = sorted(p.name for p in ctx.folder.iterdir())
    with pytest.raises(InvalidInput):
        ctx.result.save(ctx.folder / "run.json")
    assert sorted(p.name for p in ctx.folder.iterdir()) == before


def test_builtin_bases_still_catch_the_errors(ctx: SimpleNamespace) -> None:
    """Callers that only know the built-ins catch rfel_pin errors as ValueError/LookupError."""
    with pytest.raises(ValueError):
        RobustFEL(ctx.arm, dt=1e-3, K_D=-1.0)
    with pytest.raises(LookupError):
        load_robot("nosuch")
    with pytest.raises(FileNotFoundError):
        load_robot(Path("/no/such/arm.urdf"))


# ---------------------------------------------------------------------------- the CLI
CLI_CASES = [
    ("cli-unknown-robot", ["simulate", "nosuch"], ("unknown robot 'nosuch'", "twolink")),
    ("cli-missing-urdf", ["simulate", "/no/such/arm.urdf"], ("/no/such/arm.urdf", "not exist")),
    ("cli-malformed-urdf", ["simulate", "{folder}/malformed.urdf"], ("malformed.urdf", "parse")),
    ("cli-floating-base", ["simulate", "{folder}/floating.urdf"], ("floating base", "fixed")),
    ("cli-dt-zero", ["simulate", "twolink", "--dt", "0"], ("--dt", "> 0")),
    ("cli-duration-negative", ["simulate", "twolink", "--duration", "-1"], ("--duration", "> 0")),
    ("cli-unknown-controller", ["simulate", "twolink", "--controller", "mpc"],
     ("'mpc'", "robust_fel")),
    ("cli-unknown-basis", ["simulate", "twolink", "--basis", "neural"], ("'neural'", "table1")),
    ("cli-negative-gain", ["simulate", "twolink", "--gain", "K_D=-1"], ("K_D", "positive")),
    ("cli-negative-gamma", ["simulate", "twolink", "--gain", "gamma=-0.1"],
     ("gamma", "positive")),
    ("cli-unknown-gain", ["simulate", "twolink", "--gain", "K_x=1"], ("K_x", "K_D")),
    ("cli-bad-save-suffix", ["simulate", "twolink", "--save", "{folder}/run.txt"],
     ("run.txt", ".npz", ".csv")),
    ("cli-negative-payload", ["simulate", "twolink", "--payload", "-1"], ("--payload", ">= 0")),
    ("cli-param-error-too-big", ["compare", "twolink", "--param-error", "2"],
     ("--param-error", "[0, 1)")),
    ("cli-unknown-command", ["simulat"], ("'simulat'", "simulate")),
]  # fmt: skip


@pytest.mark.parametrize(
    ("argv", "words"), [c[1:] for c in CLI_CASES], ids=[c[0] for c in CLI_CASES]
)
def test_cli_bad_input_exits_2_with_one_line(
    argv: list[str],
    words: tuple[str, ...],
    ctx: SimpleNamespace,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """``rfel-pin`` returns 2 and prints one ``rfel-pin: error:`` line naming the input."""
    cli = pytest.importorskip("rfel_pin.cli")
    before = sorted(p.name for p in ctx.folder.iterdir())
    code = cli.main([a.format(folder=ctx.folder) for a in argv])
    out, err = capsys.readouterr()
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rfel-pin: error: "), err
    assert "Traceback" not in out + err
    missing = [w for w in words if w not in lines[0]]
    assert not missing, f"message lacks {missing}: {lines[0]}"
    assert sorted(p.name for p in ctx.folder.iterdir()) == before  # nothing written


@pytest.mark.parametrize("engine", ["pinocchio", "mujoco"])
def test_engine_advance_checks_its_inputs(engine: str) -> None:
    """An engine's public advance (a user's own loop calls it) refuses a wrong shape, a NaN, a
    bad dt or substeps with a typed error naming it; simulate checks once and skips this."""
    if engine == "mujoco":
        pytest.importorskip("mujoco")
    from rfel_pin.exceptions import InvalidInput, NonFiniteInput, ShapeError
    from rfel_pin.simulation import Scenario

    robot = load_robot("twolink")
    plant = Scenario(engine=engine).plant(robot, 0)
    q, v, tau = robot.neutral(), np.zeros(2), np.zeros(2)
    bad = [
        ((np.zeros(3), v, tau, 0.0, 1e-3, 1), ShapeError, "q"),
        ((q, [0.0, math.nan], tau, 0.0, 1e-3, 1), NonFiniteInput, "v"),
        ((q, v, "torque", 0.0, 1e-3, 1), InvalidInput, "tau"),
        ((q, v, tau, math.inf, 1e-3, 1), NonFiniteInput, "t"),
        ((q, v, tau, 0.0, -1e-3, 1), InvalidInput, "dt"),
        ((q, v, tau, 0.0, 1e-3, 0), InvalidInput, "substeps"),
    ]
    for args, error, name in bad:
        with pytest.raises(error, match=rf"\b{name}\b"):
            plant.advance(*args)
    q1, v1 = plant.advance(q, v, tau, 0.0, 1e-3, 1)
    assert q1.shape == (2,) and np.isfinite(v1).all() and np.abs(v1).max() > 0  # gravity
