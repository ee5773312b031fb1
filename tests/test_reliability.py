"""Reliability: divergence detection, saturation without wind-up, and no lost results.

* an unstable loop raises :class:`SimulationDiverged` naming the step, time and joint, with
  the partial result attached (or returns it with ``on_divergence="stop"``);
* ``Controller.step`` refuses to hand a user loop a NaN torque;
* with torque limits the applied torque never exceeds them, and freezing the adaptation
  while saturated lets the loop recover where integrating through saturation winds up;
* Ctrl-C (a ``KeyboardInterrupt`` from an observer or the trajectory) returns the partial
  result; a failing viewer is detached and the run goes on; files are written atomically.
"""

from __future__ import annotations

import math
import os
import socket
import threading
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rfel_pin import Robot, load_robot
from rfel_pin.controllers import FEL, PD, AdaptiveFEL, RobustFEL
from rfel_pin.controllers.parts import (
    DEFAULT_PARTS,
    DesiredRegressor,
    HybridDamping,
    NoiseBand,
    SaturationFreeze,
    replace,
    without,
)
from rfel_pin.exceptions import (
    ControllerDiverged,
    Diverged,
    NonFiniteInput,
    SimulationDiverged,
)
from rfel_pin.simulation import (
    Plant,
    Scenario,
    SimulationResult,
    paper_disturbance,
    paper_scenario,
    simulate,
)
from rfel_pin.simulation import result as result_module
from rfel_pin.trajectories import CircleTrajectory, TrajectorySample

DT = 1e-3


@pytest.fixture(scope="module")
def twolink(cached_robot: Callable[[str], Robot]) -> Robot:
    return cached_robot("twolink")


@pytest.fixture(scope="module")
def circle(twolink: Robot) -> CircleTrajectory:
    return CircleTrajectory.paper(twolink)


class Recorder:
    """A fake observer that records the calls it gets, optionally failing at step ``fail_at``."""

    def __init__(self, fail_at: int | None = None, error: BaseException | None = None) -> None:
        self.fail_at, self.error = fail_at, error
        self.started = 0
        self.steps: list[int] = []
        self.ended: list[SimulationResult] = []

    def on_start(self, robot: Robot, trajectory: Any, duration: float, dt: float) -> None:
        self.started += 1

    def on_step(self, k: int, t: float, q: Any, x: Any, x_d: Any) -> None:
        if k == self.fail_at and self.error is not None:
            raise self.error
        self.steps.append(k)

    def on_end(self, result: SimulationResult) -> None:
        self.ended.append(result)


class BreaksAt:
    """The paper circle, but ``sample`` misbehaves from time ``t_bad`` on."""

    def __init__(self, inner: CircleTrajectory, t_bad: float, what: str) -> None:
        self.inner, self.t_bad, self.what = inner, t_bad, what
        self.period = inner.period

    def sample(self, t: float) -> TrajectorySample:
        q_d, v_d, a_d = self.inner.sample(t)
        if t >= self.t_bad:
            if self.what == "interrupt":
                raise KeyboardInterrupt
            q_d = q_d * math.nan
        return TrajectorySample(q_d, v_d, a_d)

    def cartesian(self, t: float) -> Any:
        return self.inner.cartesian(t)


def _finite_before_last(result: SimulationResult) -> None:
    """Every recorded series is finite except, perhaps, in its last sample."""
    for name in ("q", "v", "tau", "tau_pd", "tau_nn", "tau_r", "e", "s", "x", "x_d"):
        arr = getattr(result, name)
        assert np.isfinite(arr[:-1]).all(), name


# ---------------------------------------------------------------------------- divergence
def test_unstable_pd_raises_naming_step_time_and_joint(
    cached_robot: Callable[[str], Robot],
) -> None:
    """A wrist-unstable PD on Panda raises SimulationDiverged with the partial result."""
    panda = cached_robot("panda")
    trajectory = CircleTrajectory(panda)
    watcher = Recorder()
    ctrl = PD(panda, dt=DT, K_v=30.0)  # K_v dt / M_ii > 2 on the light wrist joints
    with pytest.raises(SimulationDiverged) as info:
        simulate(
            panda,
            ctrl,
            trajectory,
            1.0,
            scenario=Scenario(torque_limit=False),
            observers=[watcher],
        )
    err = info.value
    message = str(err)
    assert err.quantity in ("q", "v", "tau") and err.joint is not None
    assert 0 < err.step < 100 and err.time == pytest.approx(err.step * DT)
    assert f"step {err.step}" in message and f"t = {err.time:.4f} s" in message
    assert f"joint {err.joint} ({panda.joint_names[err.joint]!r})" in message
    partial = err.result
    assert isinstance(partial, SimulationResult) and partial.status == "diverged"
    assert partial.n_samples == err.step + 1 and partial.t[-1] == pytest.approx(err.time)
    assert partial.meta["failure"] == message
    _finite_before_last(partial)
    assert watcher.ended == [partial]  # observers still see the end of the run


def test_on_divergence_stop_returns_the_partial_result(
    twolink: Robot, circle: CircleTrajectory
) -> None:
    """A NaN reference at 0.05 s stops the run there with status "diverged" and no raise."""
    result = simulate(
        twolink,
        RobustFEL(twolink, dt=DT),
        BreaksAt(circle, 0.05, "nan"),
        0.2,
        on_divergence="stop",
    )
    assert result.status == "diverged"
    assert result.n_samples == 51 and result.t[-1] == pytest.approx(0.05)
    assert "step 50" in result.meta["failure"] and "t = 0.0500 s" in result.meta["failure"]
    assert "torque tau on joint 0 ('joint1') is nan" in result.meta["failure"]
    _finite_before_last(result)


def test_step_raises_instead_of_returning_nan_torque(
    twolink: Robot, circle: CircleTrajectory
) -> None:
    """An absurd Gamma overflows theta_hat; step() raises ControllerDiverged, not NaN."""
    ctrl = RobustFEL(twolink, dt=DT, Gamma=1e300)
    q_d, v_d, a_d = circle.sample(0.0)
    q = q_d + 0.01
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # NumPy's overflow warnings
        with pytest.raises(ControllerDiverged) as info:
            for k in range(10):
                ctrl.step(k * DT, q, np.zeros(2), *circle.sample(k * DT))
    err = info.value
    # a user's own loop, not a simulation: a Diverged, not a SimulationDiverged
    assert isinstance(err, Diverged) and not isinstance(err, SimulationDiverged)
    assert err.quantity == "estimate" and err.step == 1 and err.time == pytest.approx(DT)
    message = str(err)
    assert "theta_hat" in message and "step 1" in message and "reset()" in message
    ctrl.reset()
    assert np.isfinite(ctrl.theta_hat).all()


def test_step_rejects_bad_input_without_touching_the_state(
    twolink: Robot, circle: CircleTrajectory
) -> None:
    """A NaN measurement raises NonFiniteInput and leaves the learning state as it was."""
    ctrl = RobustFEL(twolink, dt=DT)
    q_d, v_d, a_d = circle.sample(0.0)
    ctrl.step(0.0, q_d + 0.01, v_d, q_d, v_d, a_d)
    theta, a_hat, steps = ctrl.theta_hat.copy(), ctrl.a_hat.copy(), ctrl.steps
    with pytest.raises(NonFiniteInput, match="v must be finite"):
        ctrl.step(DT, q_d, np.array([math.nan, 0.0]), q_d, v_d, a_d)
    assert np.array_equal(ctrl.theta_hat, theta) and np.array_equal(ctrl.a_hat, a_hat)
    assert ctrl.steps == steps


# ---------------------------------------------------------------------------- saturation
@pytest.mark.parametrize("cls", [FEL, AdaptiveFEL, RobustFEL])
def test_saturation_report_freezes_and_relaxes_the_estimates(
    cls: type[Any], twolink: Robot, circle: CircleTrajectory
) -> None:
    """report_saturation(True) moves the estimates towards their priors by dt r, and the
    next step does not integrate the learning laws; report_saturation(False) learns again."""
    ctrl = cls(twolink, dt=DT)
    q_d, v_d, a_d = circle.sample(0.0)
    q = q_d + np.array([0.05, -0.05])
    offset = np.linspace(-1.0, 1.0, ctrl.theta_hat.size)
    ctrl.theta_hat += offset
    a0 = getattr(ctrl, "a0", np.zeros(3))
    ctrl.a_hat = a0 + 1.0
    ctrl.report_saturation(True)
    parts = getattr(ctrl, "parts", ())  # RobustFEL's relaxation is its SaturationFreeze's
    relax = next((p.relax for p in parts if isinstance(p, SaturationFreeze)), None)
    k = DT * (ctrl.saturation_relax if relax is None else relax)
    np.testing.assert_allclose(ctrl.theta_hat - ctrl.theta0, (1 - k) * offset, rtol=1e-12)
    a_expected = a0 + (1 - k) if hasattr(ctrl, "a0") else a0 + 1.0
    np.testing.assert_allclose(ctrl.a_hat, a_expected, rtol=1e-12)
    theta, a_hat = ctrl.theta_hat.copy(), ctrl.a_hat.copy()
    ctrl.step(0.0, q, v_d, q_d, v_d, a_d)
    assert np.array_equal(ctrl.theta_hat, theta) and np.array_equal(ctrl.a_hat, a_hat)
    ctrl.report_saturation(False)
    ctrl.step(DT, q, v_d, q_d, v_d, a_d)
    assert not np.array_equal(ctrl.theta_hat, theta)


def test_pure_freeze_keeps_the_estimates(twolink: Robot) -> None:
    """With SaturationFreeze(relax=0) a saturated report changes nothing."""
    ctrl = RobustFEL(twolink, dt=DT, parts=replace(DEFAULT_PARTS, SaturationFreeze(relax=0.0)))
    ctrl.theta_hat += 1.0
    ctrl.a_hat = ctrl.a_hat + 1.0
    theta, a_hat = ctrl.theta_hat.copy(), ctrl.a_hat.copy()
    ctrl.report_saturation(True)
    assert np.array_equal(ctrl.theta_hat, theta) and np.array_equal(ctrl.a_hat, a_hat)


class NoFreeze(RobustFEL):
    """RobustFEL that ignores saturation reports: it learns through the clipping."""

    def report_saturation(self, saturated: bool) -> None:
        self.saturated = False


LIMIT = 35.0  # N m: below the paper circle's transient needs, above its steady ones


#: RobustFEL on the paper's law (20), as before issue 14 (docs/sensing.md): the
#: counterfactuals below show the wind-up and the wrong model on it.
PAPER_LAW = {"parts": without(DEFAULT_PARTS, DesiredRegressor, HybridDamping, NoiseBand)}


def _saturating_run(
    twolink: Robot, circle: CircleTrajectory, cls: type[Any], **options: Any
) -> Any:
    plant = Plant(
        twolink,
        friction_v=2.0,
        friction_c=1.5,
        disturbance=paper_disturbance(),
        torque_limit=[LIMIT, LIMIT],
    )
    ctrl = cls(twolink, dt=DT, **options)
    q0 = circle.q_start + np.array([0.5, -0.5])  # far off: the first 0.5 s saturate
    return ctrl, simulate(twolink, ctrl, circle, 4.0, plant=plant, q0=q0)


def test_saturation_recovers_without_wind_up(twolink: Robot, circle: CircleTrajectory) -> None:
    """Clipped torques stay within limits; after saturation the error and weights settle.

    Without the freeze the same run winds up (on the paper's law (20)): the weights grow by
    orders of magnitude and the arm never leaves saturation.
    """
    ctrl, result = _saturating_run(twolink, circle, RobustFEL)
    assert np.abs(result.tau).max() <= LIMIT + 1e-12
    saturated = (np.abs(result.tau) >= LIMIT - 1e-9).any(axis=1)
    assert saturated[:100].any(), "the scenario must saturate at first"
    assert result.t[saturated].max() < 1.0, "and leave saturation within a second"
    m = result.metrics()
    assert m["rms_cart_last"] < 1e-3  # below 1 mm over the last period
    true = np.array(ctrl.theta0, dtype=float)  # the plant's parameters: the URDF's, and
    true[list(ctrl.basis.groups["viscous"])] = 2.0  # its friction
    true[list(ctrl.basis.groups["coulomb"])] = 1.5
    scale = float(np.linalg.norm(true))
    assert f"{scale:.2f}" == "4.53"  # docs/robustness.md section 3 quotes it
    assert result.weight_norm.max() < 1.5 * scale

    _, wound_up = _saturating_run(twolink, circle, NoFreeze, **PAPER_LAW)
    assert wound_up.weight_norm.max() > 100 * scale
    clipped = (np.abs(wound_up.tau) >= LIMIT - 1e-9).any(axis=1)
    assert clipped[wound_up.t > 3.0].all()  # it never leaves saturation
    assert wound_up.metrics()["rms_cart_last"] > 10 * m["rms_cart_last"]
    assert np.abs(wound_up.tau).max() <= LIMIT + 1e-12


def test_a_model_learnt_into_saturation_is_undone(twolink: Robot, circle: CircleTrajectory) -> None:
    """Monte-Carlo draw 12 of benchmarks/monte_carlo.py: the first 20 ms teach a wrong model
    that holds the torque at its 300 N m limit.  On the paper's law (20) a pure freeze keeps
    it (an error of centimetres to metres); the relaxation towards theta0 undoes it and the arm
    tracks to below 1 mm, with that law and with the defaults.

    The frozen run's error is not a stable number: a wrong model held at the torque limit
    amplifies rounding: two implementations of the same step, equal to 1e-12 per step, ended
    it at 2.04 m and 0.023 m.  Hence the bound 10 mm, ten times the relaxed runs' bound."""
    scenario = paper_scenario().with_(
        payload=0.5016, friction_v=2.8935, friction_c=2.1701, disturbance_scale=0.568
    )
    q0 = circle.q_start + np.array([-0.0641, -0.0300])
    errors = {}
    for relax, options in ((0.0, PAPER_LAW), (100.0, PAPER_LAW), (100.0, {})):
        parts = replace(options.get("parts", DEFAULT_PARTS), SaturationFreeze(relax=relax))
        ctrl = RobustFEL(twolink, dt=DT, parts=parts)
        result = simulate(twolink, ctrl, circle, 6.0, scenario=scenario, q0=q0)
        errors[relax, bool(options)] = result.metrics()["rms_cart_last"]
    assert errors[0.0, True] > 1e-2
    assert errors[100.0, True] < 1e-3
    assert errors[100.0, False] < 1e-3


# ---------------------------------------------------------------------------- interrupts
def test_keyboard_interrupt_from_an_observer_returns_the_partial_result(
    twolink: Robot, circle: CircleTrajectory, tmp_path: Path
) -> None:
    """Ctrl-C in on_step is not swallowed as an observer failure: the run stops, warns,
    and returns what it has with status "interrupted"; the result saves and loads."""
    observer = Recorder(fail_at=100, error=KeyboardInterrupt())
    with pytest.warns(RuntimeWarning, match="interrupted at step 100"):
        result = simulate(twolink, RobustFEL(twolink, dt=DT), circle, 1.0, observers=[observer])
    assert result.status == "interrupted"
    assert result.n_samples == 101 and result.t[-1] == pytest.approx(0.1)
    assert observer.ended == [result]  # still attached: on_end got the partial result
    loaded = SimulationResult.load(result.save(tmp_path / "interrupted.npz"))
    assert loaded.status == "interrupted" and loaded.n_samples == 101


def test_keyboard_interrupt_from_the_trajectory(twolink: Robot, circle: CircleTrajectory) -> None:
    """An interrupt raised while sampling the reference at 0.2 s keeps the samples before."""
    with pytest.warns(RuntimeWarning, match="interrupted"):
        result = simulate(
            twolink, PD(twolink, dt=DT), BreaksAt(circle, 0.2, "interrupt"), 1.0, record_every=10
        )
    assert result.status == "interrupted"
    assert result.t[-1] == pytest.approx(0.19) and np.isfinite(result.q).all()


def test_keyboard_interrupt_in_on_start(twolink: Robot, circle: CircleTrajectory) -> None:
    """Even an interrupt before the first step returns an (empty) interrupted result."""

    class StopAtStart(Recorder):
        def on_start(self, *args: Any) -> None:
            raise KeyboardInterrupt

    with pytest.warns(RuntimeWarning, match="interrupted"):
        result = simulate(twolink, PD(twolink, dt=DT), circle, 1.0, observers=[StopAtStart()])
    assert result.status == "interrupted" and result.n_samples == 0


# ---------------------------------------------------------------------------- observers
def test_a_failing_observer_is_detached_and_the_run_goes_on(
    twolink: Robot, circle: CircleTrajectory, tmp_path: Path
) -> None:
    """A viewer losing its server (ConnectionError at step 10) warns, is detached, and the
    run completes and saves; a healthy observer beside it sees every step."""
    broken = Recorder(fail_at=10, error=ConnectionError("meshcat server went away"))
    healthy = Recorder()
    with pytest.warns(UserWarning, match="failed in on_step.*went away"):
        result = simulate(
            twolink, RobustFEL(twolink, dt=DT), circle, 0.5, observers=[broken, healthy]
        )
    assert result.status == "completed" and result.n_samples == 501
    assert broken.steps == list(range(10)) and broken.ended == []
    assert healthy.steps == list(range(501)) and healthy.ended == [result]
    assert SimulationResult.load(result.save(tmp_path / "run.npz")).n_samples == 501


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def test_live_viewer_on_a_closed_port_does_not_stop_the_run(
    twolink: Robot, circle: CircleTrajectory
) -> None:
    """rfel_pin.viz.LiveViewer with no server behind its port warns and switches off."""
    live = pytest.importorskip("rfel_pin.viz.live")
    with pytest.warns(RuntimeWarning, match="switched off"):
        viewer = live.LiveViewer(
            zmq_url=f"tcp://127.0.0.1:{_free_port()}", timeout=0.1, realtime=False
        )
        result = simulate(twolink, PD(twolink, dt=DT), circle, 0.2, observers=[viewer])
    assert not viewer.enabled
    assert result.status == "completed" and result.n_samples == 201


def test_live_viewer_whose_server_dies_mid_run(twolink: Robot, circle: CircleTrajectory) -> None:
    """A fake meshcat-server that stops answering after ~10 frames: the viewer warns and
    switches off, the run completes and the other observers see every step."""
    live = pytest.importorskip("rfel_pin.viz.live")
    zmq = pytest.importorskip("zmq")
    context = zmq.Context.instance()
    server = context.socket(zmq.REP)
    server.setsockopt(zmq.LINGER, 0)
    port = server.bind_to_random_port("tcp://127.0.0.1")

    def serve(answers: int) -> None:
        for _ in range(answers):
            if not server.poll(5000):
                break
            server.recv_multipart()
            server.send(b"http://127.0.0.1:7000/static/")
        server.close(linger=0)

    # the connection and the scene take ~27 requests, a frame ~7: this dies mid-run
    thread = threading.Thread(target=serve, args=(100,), daemon=True)
    thread.start()
    try:
        with pytest.warns(RuntimeWarning, match="switched off"):
            viewer = live.LiveViewer(
                zmq_url=f"tcp://127.0.0.1:{port}", timeout=0.2, realtime=False, fps=200.0
            )
            assert viewer.enabled
            healthy = Recorder()
            result = simulate(twolink, PD(twolink, dt=DT), circle, 0.3, observers=[viewer, healthy])
    finally:
        thread.join(timeout=10)
    assert not viewer.enabled
    assert 0 < viewer.frames < 60  # it drew frames, then the server went away
    assert result.status == "completed" and result.n_samples == 301
    assert healthy.steps == list(range(301))


# ---------------------------------------------------------------------------- atomic files
@pytest.fixture(scope="module")
def short_result(twolink: Robot, circle: CircleTrajectory) -> SimulationResult:
    return simulate(twolink, PD(twolink, dt=DT), circle, 0.05)


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
@pytest.mark.parametrize("error", [OSError("disk full"), KeyboardInterrupt()])
def test_a_failing_write_leaves_no_file_and_no_temp_file(
    suffix: str,
    error: BaseException,
    short_result: SimulationResult,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Whether the rename fails or Ctrl-C hits it, the folder is left as it was."""

    def broken_replace(src: Any, dst: Any) -> None:
        raise error

    monkeypatch.setattr(result_module.os, "replace", broken_replace)
    with pytest.raises(type(error)):
        short_result.save(tmp_path / f"run{suffix}")
    assert list(tmp_path.iterdir()) == []


def test_a_failing_overwrite_keeps_the_old_file(
    short_result: SimulationResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A write that dies halfway leaves the previous file intact and no temp file."""
    target = short_result.save(tmp_path / "run.npz")
    before = target.read_bytes()
    real_fdopen = os.fdopen

    class DiesHalfway:
        def __init__(self, fh: Any) -> None:
            self.fh = fh

        def __enter__(self) -> DiesHalfway:
            return self

        def __exit__(self, *exc: Any) -> None:
            self.fh.close()

        def fileno(self) -> int:
            return int(self.fh.fileno())

        def write(self, data: bytes) -> None:
            self.fh.write(data[: len(data) // 2])
            raise OSError("no space left on device")

    monkeypatch.setattr(
        result_module.os, "fdopen", lambda fd, mode: DiesHalfway(real_fdopen(fd, mode))
    )
    with pytest.raises(OSError, match="no space"):
        short_result.save(target)
    assert target.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["run.npz"]
    assert SimulationResult.load(target).n_samples == short_result.n_samples


def test_saved_files_get_the_usual_permissions(
    short_result: SimulationResult, tmp_path: Path
) -> None:
    """The temporary file's private mode (0600) is not passed on to the result file."""
    umask = os.umask(0o022)
    os.umask(umask)
    for name in ("run.npz", "run.csv"):
        mode = short_result.save(tmp_path / name).stat().st_mode & 0o777
        assert mode == 0o666 & ~umask


def test_panda_under_the_paper_disturbance_keeps_its_bound_estimate() -> None:
    """The Panda from rest on its circle, with the paper's disturbance on every joint (2 and
    1 N m sinusoids, no friction), 4 s of RobustFEL's defaults: no burst of the bound estimate
    (rho_hat stays below 1e3 N m; 20 measured) and the last period within 2 mm (1.25 mm).
    The hybrid model's damping through the learned inertia (docs/math.md §9.13) burst here:
    rho_hat 1.5e5 and Phi 1e8 at 0.46 s, 2.55 mm; through the URDF's it does not."""
    robot = load_robot("panda")
    scenario = paper_scenario(friction=False)
    result = simulate(
        robot, RobustFEL(robot, dt=DT), CircleTrajectory(robot), 4.0, scenario=scenario
    )
    assert result.rho_hat.max() < 1e3
    assert result.metrics()["rms_cart_last"] < 2e-3


def test_the_learned_inertia_of_the_panda_run_is_not_a_damping() -> None:
    """The cause of the burst above (docs/math.md §9.13): in the same run, the weights'
    inertia ``M_hat(q_d)`` (its columns ``Y(q_d, 0, 0, e_i) theta_hat - Y(q_d, 0, 0, 0)
    theta_hat``, numpy's eigenvalues here) becomes indefinite, and ``K_D + k M_hat Lambda``
    gives the velocity error's sampled loop a growing mode (``min Re eig(dt M^-1 (K_D + k
    M_hat Lambda)) < 0``: -0.37 measured at 0.86 s); through the URDF's ``M0`` the same loop
    decays at every sample (>= 0.014)."""
    robot = load_robot("panda")
    rows: list[tuple[float, float, float]] = []

    class Logged(RobustFEL):
        def update(self, t: float, q: Any, v: Any, q_d: Any, v_d: Any, a_d: Any) -> Any:
            signals = super().update(t, q, v, q_d, v_d, a_d)
            if self.steps % 20 == 0:
                z = np.zeros(robot.nv)
                bias = self.basis.slotine_li(q_d, z, z, z) @ self.theta_hat
                m_hat = np.column_stack(
                    [self.basis.slotine_li(q_d, z, z, u) @ self.theta_hat - bias for u in np.eye(7)]
                )
                ed = signals.e_dot
                norm = math.sqrt(ed @ self.P @ ed)
                k = max(0.0, 1.0 - signals.extras["band"] / norm) if norm > 0 else 0.0
                m = robot.mass_matrix(q)
                m0 = robot.mass_matrix(q_d)

                def rate(damping: np.ndarray) -> float:
                    return float(np.linalg.eigvals(DT * np.linalg.solve(m, damping)).real.min())

                rows.append(
                    (
                        float(np.linalg.eigvalsh(0.5 * (m_hat + m_hat.T)).min()),
                        rate(self.K_D + k * m_hat @ self.Lambda),
                        rate(self.K_D + k * m0 @ self.Lambda),
                    )
                )
            return signals

    scenario = paper_scenario(friction=False)
    simulate(robot, Logged(robot, dt=DT), CircleTrajectory(robot), 1.0, scenario=scenario)
    min_eig, rate_learned, rate_urdf = (np.array(c) for c in zip(*rows, strict=True))
    assert min_eig.min() < -0.05
    assert rate_learned.min() < -0.1
    assert rate_urdf.min() > 0.0
