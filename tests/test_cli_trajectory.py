"""Joint-space trajectories end to end (issue 13's one-joint arm): ``--trajectory joint`` of
``rfel-pin simulate / compare / sweep``, the defaults of ``JointTrajectory.sinusoid``, and the
HTML replay, live view and figures of a run without a Cartesian target.

The oracle of the arm is written here: the tip pendulum of ``urdf_models.tip_pendulum`` puts
its end effector at ``(-0.4 sin q, 0, 0.1 - 0.4 cos q)`` [m], and the default sinusoid on it is
``q_d(t) = 0.2 sin(pi t)`` [rad] (0.2 rad is below a tenth of its 5.6 rad range and half its
3 rad/s velocity limit over ``2 pi 0.5``).
"""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path

import numpy as np
import pytest
import urdf_models as um
from test_viz import FakeWindow, _payload, line_points

from rfel_pin import JointTrajectory, UnknownName, UnreachableTrajectory, cli, load_robot
from rfel_pin.comparison import default_trajectory
from rfel_pin.simulation import SimulationResult
from rfel_pin.sweep import sweep

AMPLITUDE, OMEGA = 0.2, math.pi  # the default sinusoid on the pendulum [rad], [rad/s]


def tip(q: np.ndarray) -> np.ndarray:
    """The pendulum's end effector at joint angles ``q`` (shape ``(F,)``) [m], ``(F, 3)``."""
    q = np.asarray(q, dtype=float).reshape(-1)
    return np.stack([-0.4 * np.sin(q), 0.0 * q, 0.1 - 0.4 * np.cos(q)], axis=1)


def q_desired(t: np.ndarray) -> np.ndarray:
    return AMPLITUDE * np.sin(OMEGA * np.asarray(t, dtype=float))


@pytest.fixture(scope="module")
def urdf(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return um.write(tmp_path_factory.mktemp("pendulum") / "pendulum.urdf", um.tip_pendulum())


@pytest.fixture(scope="module")
def pendulum(urdf: Path):
    robot = load_robot(urdf)
    assert robot.nv == 1 and robot.ee_frame == "tip"  # the CLI's choice too
    return robot


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# ---------------------------------------------------------------------- the trajectory
def test_default_joint_sinusoid_swings_about_the_start_within_the_limits(tmp_path: Path) -> None:
    """The default amplitude is 0.2 rad (0.05 m prismatic), at most a tenth of the range and
    half the velocity limit over 2 pi f: each joint's q_d(t) - q_d(0) = A sin(pi t), about
    the default centre or a given q0."""
    bodies = [
        um.Body("wide"),  # range 5.6 rad: the cap, 0.2 rad
        um.Body("narrow", axis=(0.0, 1.0, 0.0), lower=-0.5, upper=0.5),  # 0.1 rad
        um.Body("slow", axis=(1.0, 0.0, 0.0), velocity=0.2),  # 0.5 * 0.2 / pi rad
        um.Body("slide", type="prismatic", axis=(1.0, 0.0, 0.0), lower=0.0, upper=1.0),
    ]
    robot = load_robot(um.write(tmp_path / "four.urdf", um.arm("four", bodies)))
    expected = np.array([0.2, 0.1, 0.5 * 0.2 / math.pi, 0.05])  # slide: 0.05 m < 0.1 m
    traj = JointTrajectory.sinusoid(robot)
    assert traj.period == pytest.approx(2.0)
    ts = np.linspace(0.0, 2.0, 41)
    q_d = traj.sample_many(ts).q_d
    np.testing.assert_allclose(q_d - q_d[0], np.sin(math.pi * ts)[:, None] * expected, atol=1e-12)
    assert (q_d >= robot.lower_limit).all() and (q_d <= robot.upper_limit).all()
    # the centre: the middle of the limits unless the arm is lighter there than elsewhere
    # (tests/test_joint_default_pose.py); q0= sets it, with the same default amplitude
    middle = (robot.lower_limit + robot.upper_limit) / 2
    about_middle = JointTrajectory.sinusoid(robot, q0=middle).sample_many(ts).q_d
    np.testing.assert_allclose(about_middle[0], middle, atol=1e-12)
    np.testing.assert_allclose(about_middle - middle, q_d - q_d[0], atol=1e-12)
    np.testing.assert_allclose(
        JointTrajectory.sinusoid(robot, amplitude=0.05).sample(0.5).q_d - q_d[0], 0.05
    )


def test_default_trajectory_kinds_and_a_typed_error_for_an_unknown_one(pendulum) -> None:
    """default_trajectory(robot, "joint") is the default sinusoid; an unknown kind raises
    UnknownName naming the valid kinds; the circle refuses one joint naming the CLI option."""
    traj = default_trajectory(pendulum, "joint")
    ts = np.array([0.0, 0.25, 0.5, 1.3])
    np.testing.assert_allclose(traj.sample_many(ts).q_d[:, 0], q_desired(ts), atol=1e-12)
    with pytest.raises(UnknownName, match="unknown trajectory 'line'.*circle, joint"):
        default_trajectory(pendulum, "line")
    with pytest.raises(UnreachableTrajectory, match="--trajectory joint"):
        default_trajectory(pendulum)


# ---------------------------------------------------------------------- rfel-pin simulate
def test_simulate_joint_trajectory_on_a_pendulum_writes_the_replay(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, urdf: Path
) -> None:
    """`simulate PENDULUM --trajectory joint --html --save` exits 0 with joint errors (no
    Cartesian figures to show); the replay holds the arm's frames, the trail of the run, the
    desired path (the end effector under q_d) and the desired point, and says so."""
    html, npz = tmp_path / "run.html", tmp_path / "run.npz"
    argv = ["simulate", str(urdf), "--trajectory", "joint", "--duration", "2.5", "--quiet"]
    code, out, err = run(capsys, *argv, "--html", str(html), "--save", str(npz))
    assert code == 0 and err == "", err
    assert f"wrote {html}" in out
    assert "no Cartesian errors: the trajectory is joint-space" in out
    joint_row = next(line for line in out.splitlines() if line.startswith("RMS joint error"))
    whole, last = (float(x) for x in joint_row.split()[-2:])  # [mrad]
    assert 0 < last < whole < 5.0
    assert next(ln for ln in out.splitlines() if ln.startswith("RMS Cartesian")).split()[-2:] == [
        "-",
        "-",
    ]
    result = SimulationResult.load(npz)
    assert result.status == "completed"
    np.testing.assert_allclose(result.q_d[:, 0], q_desired(result.t), atol=1e-12)

    payload, commands = _payload(html.read_text(encoding="utf-8"))
    assert "joint-space trajectory: desired path = end effector under q_d" in payload["caption"]
    (desired,) = [
        c for c in commands if c["type"] == "set_object" and c["path"].endswith("desired")
    ]
    pts = line_points(desired)  # the last period (2 s) of q_d, through the arm's kinematics
    angle = np.arctan2(-pts[:, 0], 0.1 - pts[:, 2])
    np.testing.assert_allclose(pts, tip(angle), atol=1e-6)  # on the tip's arc (float32)
    assert angle.min() == pytest.approx(-AMPLITUDE, abs=2e-3)
    assert angle.max() == pytest.approx(AMPLITUDE, abs=2e-3)
    frames = np.array(payload["trail_times"])
    assert frames.shape == (2 * 30 + 16,) and frames[-1] == pytest.approx(2.5)
    (trail,) = [c for c in commands if c["type"] == "set_object" and c["path"].endswith("trail")]
    k = np.searchsorted(result.t, frames - 1e-9)
    np.testing.assert_allclose(line_points(trail), tip(result.q[k, 0]), atol=1e-6)
    clips = {a["path"]: a["clip"]["tracks"] for a in commands[-1]["animations"]}
    assert {"/meshcat/robot/joints/1", "/meshcat/robot/joints/ee"} <= set(clips)
    (position,) = [t for t in clips["/meshcat/task/marker"] if t["name"] == ".position"]
    marker = np.array([key["value"] for key in position["keys"]])
    np.testing.assert_allclose(marker, tip(q_desired(result.t[k])), atol=1e-9)
    (ee,) = [t for t in clips["/meshcat/robot/joints/ee"] if t["name"] == ".position"]
    np.testing.assert_allclose([key["value"] for key in ee["keys"]], tip(result.q[k, 0]), atol=1e-9)


def test_simulate_circle_on_one_joint_names_the_option_and_a_bad_name_is_a_usage_error(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, urdf: Path
) -> None:
    """The default circle on a pendulum exits 2 in one line naming --trajectory joint; an
    unknown trajectory name exits 2 naming the choices; neither writes a file."""
    html = tmp_path / "run.html"
    code, out, err = run(capsys, "simulate", str(urdf), "--quiet", "--html", str(html))
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("rfel-pin: error: ")
    assert "circle needs a plane" in err and "--trajectory joint" in err
    code, out, err = run(capsys, "simulate", str(urdf), "--trajectory", "line")
    assert code == 2 and "invalid choice: 'line' (choose from 'circle', 'joint')" in err
    assert not html.exists()


# ---------------------------------------------------------------------- compare and sweep
def test_compare_joint_trajectory_on_a_pendulum(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, urdf: Path
) -> None:
    """`compare PENDULUM --trajectory joint` runs every controller on the joint sinusoid: each
    row has a finite joint error and no Cartesian one, and the figure is written."""
    out_dir = tmp_path / "cmp"
    argv = ["compare", str(urdf), "--trajectory", "joint", "--duration", "1", "--quiet"]
    code, out, err = run(capsys, *argv, "--out", str(out_dir))
    assert code == 0, err
    assert all(line.startswith("rfel-pin: warning:") for line in err.splitlines()), err
    assert "no Cartesian errors: the trajectory is joint-space" in out
    with (out_dir / "compare.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [r["controller"] for r in rows] == [
        "pd",
        "computed_torque",
        "fel",
        "adaptive_fel",
        "robust_fel",
    ]
    for r in rows:
        assert r["status"] == "completed"
        assert math.isnan(float(r["RMS cart last [mm]"]))
        assert 0 < float(r["RMS joint last [mrad]"]) < 50
    assert (out_dir / "comparison.png").stat().st_size > 0


def test_sweep_joint_trajectory_summarises_the_joint_error(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, urdf: Path
) -> None:
    """`sweep PENDULUM --trajectory joint` runs every trial on the sinusoid (the default
    metric becomes rms_joint_last, finite); sweep(..., trajectory=) refuses an unknown kind
    before any trial."""
    out_dir = tmp_path / "sw"
    argv = ["sweep", str(urdf), "--trajectory", "joint", "--grid", "gamma=5,50"]
    code, out, err = run(
        capsys, *argv, "--duration", "0.5", "--backend", "serial", "--out", str(out_dir), "-q"
    )
    assert code == 0, err
    assert "rms_joint_last" in out
    with (out_dir / "sweep.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [r["status"] for r in rows] == ["completed", "completed"]
    assert all(0 < float(r["rms_joint_last"]) < 0.05 for r in rows)
    result = sweep(str(urdf), trajectory="joint", duration=0.2, backend="serial")
    assert result.meta["trajectory"] == "joint"
    assert result.rows[0]["status"] == "completed"
    with pytest.raises(UnknownName, match="unknown trajectory 'line'"):
        sweep(str(urdf), trajectory="line", duration=0.2, backend="serial")


# ---------------------------------------------------------------------- live view and figures
def test_live_view_and_replay_of_a_joint_run_draw_the_path_under_q_d(pendulum) -> None:
    """The live view of a joint-space run (which raised 'desired path must be finite')
    draws the end effector's path under q_d over one period, closed, and a marker on it;
    replay does the same from the result."""
    from rfel_pin import RobustFEL, Scenario, simulate
    from rfel_pin.viz import LiveViewer, desired_path, frame_indices, replay
    from rfel_pin.viz._meshcat import meshcat

    window = FakeWindow()
    live = LiveViewer(meshcat.Visualizer(window=window), realtime=False, fps=30)
    traj = JointTrajectory.sinusoid(pendulum)
    result = simulate(
        pendulum, RobustFEL(pendulum, dt=1e-3), traj, 1.0, scenario=Scenario(), observers=[live]
    )
    assert live.enabled and live.frames == 31
    (desired,) = window.of("set_object", "/meshcat/task/desired")
    pts = line_points(desired)
    np.testing.assert_allclose(
        pts[:-1], tip(q_desired(np.linspace(0, 2, 240, endpoint=False))), atol=1e-6
    )
    np.testing.assert_allclose(pts[-1], pts[0])  # closed: one period
    markers = window.of("set_transform", "/meshcat/task/marker")
    assert len(markers) == 32  # one per frame and the last sample
    np.testing.assert_allclose(np.array(markers[-1]["matrix"])[12:15], tip(q_desired(1.0))[0])

    assert desired_path(result)[0].shape == (0, 3)  # no robot: no target to draw
    window = FakeWindow()
    replay(result, pendulum, viewer=meshcat.Visualizer(window=window), realtime=False)
    shown = line_points(window.of("set_object", "/meshcat/task/desired")[-1])
    rows = np.linspace(0, result.n_samples - 1, 400).round().astype(int)  # 1 s < one period
    np.testing.assert_allclose(shown, tip(q_desired(result.t[rows])), atol=1e-6)
    markers = [
        np.array(m["matrix"])[12:15] for m in window.of("set_transform", "/meshcat/task/marker")
    ]
    frames = frame_indices(result.t, 30)
    assert len(markers) == len(frames) + 1  # one per frame, then the last sample
    np.testing.assert_allclose(markers[:-1], tip(q_desired(result.t[frames])), atol=1e-9)
    np.testing.assert_allclose(markers[-1], tip(result.q_d[-1, 0])[0], atol=1e-9)


def test_comparison_figure_of_joint_runs_plots_the_joint_error(pendulum) -> None:
    """Runs without a Cartesian target are compared by their joint error [mrad]."""
    from rfel_pin import PD, Scenario, simulate
    from rfel_pin.viz import figures as F

    result = simulate(
        pendulum,
        PD(pendulum, dt=1e-3),
        JointTrajectory.sinusoid(pendulum),
        0.5,
        scenario=Scenario(),
    )
    fig = F.plot_comparison({"pd": result})
    ax = fig.axes[0]
    assert "mrad" in ax.get_ylabel() and ax.get_title() == "joint tracking error"
    np.testing.assert_allclose(ax.get_lines()[0].get_ydata(), 1e3 * np.abs(result.e[:, 0]))
    assert fig.axes[1].patches[0].get_height() == pytest.approx(
        1e3 * result.metrics()["rms_joint_last"]
    )


# ---------------------------------------------------------------------- the README's commands
def test_every_rfel_pin_command_of_the_readme_parses() -> None:
    """Each `rfel-pin ...` line of README.md's shell blocks (the command-line section, the
    sweep examples) is accepted by the real parser: options documented there exist, and
    --trajectory joint among them."""
    import shlex

    from rfel_pin.cli.commands import build_parser

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    lines, fence = [], ""  # the lines of the sh and plain code blocks
    for line in readme.splitlines():
        if line.startswith("```"):
            fence = "" if fence else line[3:] or "plain"
        elif fence in ("sh", "plain"):
            lines.append(line.split(" #")[0].strip())
    commands = [ln.split("rfel-pin", 1)[1] for ln in lines if re.match(r"(\S*/)?rfel-pin ", ln)]
    assert len(commands) >= 10 and any("--trajectory joint" in c for c in commands)
    parser = build_parser()
    for command in commands:
        args = parser.parse_args(shlex.split(command))
        assert callable(args.func), command
