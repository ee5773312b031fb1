"""Every public option changes what it says it changes: each test here fails if the option
is ignored.  Oracles are Pinocchio's own functions or a run through the Python API with the
same setting; the CLI is called in-process as ``rfel_pin.cli.main([...])``."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import rfel_pin as rp
from rfel_pin import FEL, AdaptiveFEL, ComputedTorque, RobustFEL, SimulationResult, simulate
from rfel_pin.cli import main
from rfel_pin.controllers.parts import LayerCap
from rfel_pin.simulation import paper_scenario
from rfel_pin.trajectories import CircleTrajectory

REPO = Path(__file__).resolve().parents[1]
Q = np.array([0.3, -0.7])
V = np.array([0.4, -0.2])
Q_D = np.array([0.31, -0.69])
V_D = np.array([0.45, -0.25])
A_D = np.array([1.0, -2.0])


@pytest.fixture(scope="module")
def twolink() -> rp.Robot:
    return rp.load_robot("twolink")


def _mat(x: Any, n: int) -> np.ndarray:
    """A gain attribute as an ``n x n`` matrix (scalar, vector or matrix)."""
    a = np.asarray(x, dtype=float)
    return a * np.eye(n) if a.ndim == 0 else np.diag(a) if a.ndim == 1 else a


def _sym(m: np.ndarray) -> np.ndarray:
    return np.triu(m) + np.triu(m, 1).T


# ---------------------------------------------------------------------- controller options
def test_computed_torque_uses_model_robot(twolink: rp.Robot) -> None:
    """``ComputedTorque(model_robot=...)``: the torque is ``rnea`` of that model at
    ``a_d + K_v edot + K_p e``, not of ``robot``."""
    heavy = twolink.with_parameters(1.5 * twolink.parameters())
    ctrl = ComputedTorque(twolink, dt=1e-3, model_robot=heavy)
    tau = np.array(ctrl.step(0.0, Q, V, Q_D, V_D, A_D))
    n = twolink.nv
    a = A_D + _mat(ctrl.K_v, n) @ (V_D - V) + _mat(ctrl.K_p, n) @ (Q_D - Q)
    expected = pin.rnea(heavy.model, heavy.model.createData(), Q, V, a)
    nominal = pin.rnea(twolink.model, twolink.model.createData(), Q, V, a)
    np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-12)
    assert np.abs(expected - nominal).max() > 1.0


@pytest.mark.parametrize("phi_on", ["desired", "measured"])
def test_fel_phi_on_chooses_where_the_basis_is_evaluated(twolink: rp.Robot, phi_on: str) -> None:
    """FEL with the URDF's own parameters on the rigid basis: ``tau_nn`` is the inverse
    dynamics at the desired ``(q_d, v_d, a_d)`` (``phi_on="desired"``) or at the measured
    ``(q, v)`` with ``a_d`` (``"measured"``)."""
    ctrl = FEL(twolink, dt=1e-3, basis="pinocchio-rigid", theta0="nominal", phi_on=phi_on)
    ctrl.step(0.0, Q, V, Q_D, V_D, A_D)
    data = twolink.model.createData()
    at = {"desired": (Q_D, V_D), "measured": (Q, V)}
    other = "measured" if phi_on == "desired" else "desired"
    expected = pin.rnea(twolink.model, data, *at[phi_on], A_D)
    wrong = pin.rnea(twolink.model, data, *at[other], A_D)
    np.testing.assert_allclose(ctrl.tau_nn, expected, rtol=1e-10, atol=1e-10)
    assert np.abs(expected - wrong).max() > 1e-2


def _robust_first_step(robot: rp.Robot, q_d: Any = Q_D, v_d: Any = V_D, **kw: Any) -> RobustFEL:
    ctrl = RobustFEL(robot, dt=1e-3, basis="pinocchio-rigid", **kw)
    ctrl.step(0.0, Q, V, q_d, v_d, A_D)
    return ctrl


def _s(ctrl: RobustFEL, q_d: Any = Q_D, v_d: Any = V_D) -> np.ndarray:
    return (v_d - V) + _mat(ctrl.Lambda, 2) @ (q_d - Q)


@pytest.mark.parametrize("c", [0.5, 0.125])
def test_boundary_gain_sets_the_sampled_layer(twolink: rp.Robot, c: float) -> None:
    """The LayerCap part with the share ``c``: the layer is at least
    ``rho^2 dt lambda_max(M(q)^-1) / c`` wide (P = I, M at the first step's q, from CRBA),
    and the inner case of (19) uses it: ``tau_r = rho^2 s / Phi_eff``."""
    rho, v_d = 5.0, V + np.array([0.01, -0.005])  # q_d = q: s = v_d - v, small
    ctrl = _robust_first_step(
        twolink, Q, v_d, a0=(rho, 0.0, 0.0), Phi0=1e-6, parts=(LayerCap(share=c),)
    )
    m = _sym(pin.crba(twolink.model, twolink.model.createData(), Q))
    phi_eff = rho**2 * 1e-3 * np.linalg.eigvalsh(np.linalg.inv(m)).max() / c
    s = _s(ctrl, Q, v_d)
    assert rho * np.linalg.norm(s) <= phi_eff  # inner case
    np.testing.assert_allclose(ctrl.tau_r, rho**2 * s / phi_eff, rtol=1e-9, atol=1e-12)


def test_theta0_array_is_the_initial_model(twolink: rp.Robot) -> None:
    """``theta0`` as an array: ``theta_hat`` starts there, and by linearity of the basis the
    first ``tau_nn`` of AdaptiveFEL with ``theta0 = 0.7 pi`` is 0.7 x ``M a_r + C v_r + g``
    of the URDF's model (Pinocchio's CRBA, Coriolis matrix and gravity)."""
    theta0 = 0.7 * twolink.parameters()
    ctrl = AdaptiveFEL(twolink, dt=1e-3, basis="pinocchio-rigid", theta0=theta0)
    np.testing.assert_array_equal(ctrl.theta_hat, theta0)
    ctrl.step(0.0, Q, V, Q_D, V_D, A_D)
    lam = _mat(ctrl.Lambda, 2)
    v_r, a_r = V_D + lam @ (Q_D - Q), A_D + lam @ (V_D - V)
    model, data = twolink.model, twolink.model.createData()
    m = _sym(pin.crba(model, data, Q))
    c = pin.computeCoriolisMatrix(model, data, Q, V)
    g = pin.computeGeneralizedGravity(model, data, Q)
    np.testing.assert_allclose(ctrl.tau_nn, 0.7 * (m @ a_r + c @ v_r + g), rtol=1e-9, atol=1e-9)


def test_locked_joints_are_locked_at_their_neutral_value() -> None:
    """``load_robot(locked_joints=["joint2"])``: the reduced arm's inertia and gravity are the
    full arm's at ``joint2 = 0`` (its neutral value), rows and columns of joints 1 and 3."""
    path = REPO / "robots" / "threelink.urdf"
    locked = rp.load_robot(path, locked_joints=["joint2"])
    full = pin.buildModelFromUrdf(str(path))
    data = full.createData()
    assert locked.nv == 2
    q = np.array([0.4, -0.9])
    q_full = np.array([0.4, 0.0, -0.9])
    keep = np.ix_([0, 2], [0, 2])
    m_full = _sym(pin.crba(full, data, q_full))
    np.testing.assert_allclose(locked.mass_matrix(q), m_full[keep], rtol=1e-10, atol=1e-12)
    g_full = pin.computeGeneralizedGravity(full, data, q_full)
    np.testing.assert_allclose(locked.gravity(q), g_full[[0, 2]], rtol=1e-10, atol=1e-12)
    # joint2 at another value gives another arm: the check above can tell them apart
    m_bent = _sym(pin.crba(full, data, np.array([0.4, 0.3, -0.9])))
    assert np.abs(m_bent[keep] - m_full[keep]).max() > 1e-3


# ---------------------------------------------------------------------- CLI flags
SHORT = ["--duration", "0.3", "--quiet"]


def _cli_run(capsys: pytest.CaptureFixture[str], tmp_path: Path, *args: str) -> SimulationResult:
    """``rfel-pin simulate twolink ARGS --save run.npz``, the saved result."""
    path = tmp_path / f"run{len(list(tmp_path.iterdir()))}.npz"
    code = main(["simulate", *args, *SHORT, "--save", str(path)])
    _, err = capsys.readouterr()
    assert code == 0, err
    return SimulationResult.load(path)


def _api_run(robot: rp.Robot, scenario: Any, seed: int = 0, **gains: Any) -> SimulationResult:
    ctrl = RobustFEL(robot, dt=1e-3, **gains)
    return simulate(robot, ctrl, CircleTrajectory.paper(robot), 0.3, scenario=scenario, seed=seed)


@pytest.mark.parametrize(
    ("flags", "friction", "disturbance"),
    [
        (["--no-disturbance"], True, False),
        (["--no-friction"], False, True),
        (["--no-friction", "--no-disturbance"], False, False),
        (["--friction", "--disturbance"], True, True),
    ],
)
def test_cli_friction_and_disturbance_flags_set_the_plant(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    twolink: rp.Robot,
    flags: list[str],
    friction: bool,
    disturbance: bool,
) -> None:
    """``--[no-]friction`` and ``--[no-]disturbance`` on twolink give the run of
    ``paper_scenario(friction=..., disturbance=...)`` sample by sample, and the four
    combinations differ from each other."""
    got = _cli_run(capsys, tmp_path, "twolink", *flags)
    expected = _api_run(twolink, paper_scenario(friction=friction, disturbance=disturbance))
    np.testing.assert_allclose(got.tau, expected.tau, rtol=0, atol=1e-9)
    other = _api_run(twolink, paper_scenario(friction=not friction, disturbance=disturbance))
    assert np.abs(got.tau - other.tau).max() > 1e-3
    other = _api_run(twolink, paper_scenario(friction=friction, disturbance=not disturbance))
    assert np.abs(got.tau - other.tau).max() > 1e-3


def test_cli_disturbance_turns_it_on_for_other_arms(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """Other arms run without a disturbance by default; ``--disturbance`` adds it."""
    arm = str(REPO / "robots" / "threelink.urdf")
    plain = _cli_run(capsys, tmp_path, arm)
    disturbed = _cli_run(capsys, tmp_path, arm, "--disturbance")
    assert np.abs(plain.tau - disturbed.tau).max() > 1e-3


def test_cli_seed_draws_the_parameter_errors(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, twolink: rp.Robot
) -> None:
    """``--seed N --param-error 0.2`` is ``simulate(..., seed=N)`` with the same scenario;
    another seed gives another plant."""
    got = _cli_run(capsys, tmp_path, "twolink", "--param-error", "0.2", "--seed", "3")
    scenario = paper_scenario().with_(parameter_error=0.2)
    np.testing.assert_allclose(got.q, _api_run(twolink, scenario, seed=3).q, rtol=0, atol=1e-12)
    assert np.abs(got.q - _api_run(twolink, scenario, seed=4).q).max() > 1e-9


def test_cli_gain_matrix_syntax(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, twolink: rp.Robot
) -> None:
    """``--gain "K_D=20,5;5,10"`` passes the matrix ``[[20, 5], [5, 10]]`` (rows split at
    ``;``): the run equals RobustFEL(K_D=that matrix) and differs from the default K_D."""
    got = _cli_run(capsys, tmp_path, "twolink", "--gain", "K_D=20,5;5,10")
    k = np.array([[20.0, 5.0], [5.0, 10.0]])
    np.testing.assert_allclose(got.tau, _api_run(twolink, paper_scenario(), K_D=k).tau, atol=1e-9)
    assert np.abs(got.tau - _api_run(twolink, paper_scenario()).tau).max() > 1e-3
    diagonal = _cli_run(capsys, tmp_path, "twolink", "--gain", "K_D=20,0;0,10")
    diag = _api_run(twolink, paper_scenario(), K_D=np.diag([20.0, 10.0]))
    np.testing.assert_allclose(diagonal.tau, diag.tau, rtol=0, atol=1e-9)


def test_cli_version(capsys: pytest.CaptureFixture[str]) -> None:
    """``rfel-pin --version`` prints the package version and exits 0."""
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"rfel-pin {rp.__version__}"


def test_cli_sweep_help_lists_its_options_and_an_example(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """``rfel-pin sweep --help`` exits 0 and documents each sweep option, with an example."""
    assert main(["sweep", "--help"]) == 0
    out = capsys.readouterr().out
    for flag in (
        "--grid",
        "--trials",
        "--monte-carlo",
        "--backend",
        "--jobs",
        "--scheduler",
        "--metric",
        "--no-plot",
        "--out",
    ):
        assert flag in out, flag
    assert "rfel-pin sweep " in out  # an example line


def _sweep(capsys: pytest.CaptureFixture[str], out: Path, *args: str) -> tuple[int, str, str]:
    code = main(["sweep", "twolink", "--duration", "0.1", "--quiet", "--out", str(out), *args])
    got, err = capsys.readouterr()
    return code, got, err


def test_cli_sweep_metric_is_the_summarised_column(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """``--metric max_tau``: the summary's median column is the CSV's ``max_tau``."""
    code, out, err = _sweep(
        capsys, tmp_path, "--grid", "gamma=20,80", "--backend", "serial", "--metric", "max_tau"
    )
    assert code == 0, err
    assert "median max_tau" in out
    import csv

    with open(tmp_path / "sweep.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    table = (tmp_path / "sweep.md").read_text().splitlines()[2:]
    for row, line in zip(rows, table, strict=True):
        median = line.split("|")[4].strip()
        assert float(median) == pytest.approx(float(row["max_tau"]), rel=1e-3)


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_cli_sweep_jobs_sets_the_worker_count(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, jobs: str
) -> None:
    """``--jobs N`` with joblib runs on N workers (reported in the summary line)."""
    code, out, err = _sweep(
        capsys, tmp_path, "--trials", "2", "--backend", "joblib", "--jobs", jobs, "--no-plot"
    )
    assert code == 0, err
    assert re.search(rf"on {jobs} worker\(s\) \(joblib\)", out), out


def test_cli_sweep_scheduler_is_the_address_connected_to(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """``--backend dask --scheduler tcp://127.0.0.1:9`` connects there (nothing listens, so
    it fails with an error instead of starting a local cluster as without the flag)."""
    pytest.importorskip("distributed")
    import dask

    with dask.config.set({"distributed.comm.timeouts.connect": "2s"}):
        try:
            code, _, err = _sweep(
                capsys, tmp_path, "--backend", "dask", "--scheduler", "tcp://127.0.0.1:9"
            )
        except OSError as exc:  # the connection error itself reached us: the flag was used
            assert "127.0.0.1:9" in str(exc)
            return
    assert code != 0
    assert "127.0.0.1:9" in err


def test_cli_no_plot_writes_the_tables_only(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """``compare --no-plot`` and ``sweep --no-plot`` write their tables and no figure (that
    they write figures without the flag is tests/test_cli.py's and tests/test_sweep.py's)."""
    out = tmp_path / "compare"
    code = main(
        ["compare", "twolink", "--duration", "0.1", "--quiet", "--out", str(out), "--no-plot"]
    )
    assert code == 0, capsys.readouterr().err
    assert (out / "compare.md").exists() and not list(out.glob("*.png"))
    out = tmp_path / "sweep"
    code, _, err = _sweep(capsys, out, "--grid", "gamma=20,80", "--backend", "serial", "--no-plot")
    assert code == 0, err
    assert (out / "sweep.csv").exists() and not list(out.glob("*.png"))


def test_cli_paper_jobs_reaches_run_paper(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``paper --jobs 3`` calls ``run_paper(..., n_jobs=3)`` (run_paper replaced by a
    recorder: the full run is tested elsewhere); ``--jobs 0`` is refused."""
    import rfel_pin.paper as paper

    seen: dict[str, Any] = {}

    class _Done:
        files: list[Path] = []

        def table(self) -> str:
            return "table"

    def fake(out: Any, **kw: Any) -> _Done:
        seen.update(kw)
        return _Done()

    monkeypatch.setattr(paper, "run_paper", fake)
    assert main(["paper", "--out", str(tmp_path), "--jobs", "3", "--quiet"]) == 0
    assert seen["n_jobs"] == 3
    assert main(["paper", "--out", str(tmp_path), "--jobs", "0", "--quiet"]) == 2
    capsys.readouterr()
