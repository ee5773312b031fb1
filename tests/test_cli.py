"""The ``rfel-pin`` command, run in-process through ``main([...])`` with short durations."""

from __future__ import annotations

import argparse
import ast
import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rfel_pin import cli, load_robot, tables
from rfel_pin.cli import commands
from rfel_pin.cli.arguments import controller_name
from rfel_pin.controllers import CONTROLLERS
from rfel_pin.progress import ProgressBar
from rfel_pin.simulation import SimulationResult

REPO = Path(__file__).resolve().parent.parent
SHORT = ["--duration", "0.3", "--quiet"]


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def files_in(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


# ---------------------------------------------------------------------- robots
def test_robots_lists_names_sizes_frames_and_sources(capsys: pytest.CaptureFixture[str]) -> None:
    """`robots` prints one row per registered robot with nq, nv, frame and source."""
    code, out, err = run(capsys, "robots")
    assert code == 0 and err == ""
    lines = {line.split()[0]: line.split() for line in out.splitlines()[2:] if line.strip()}
    assert lines["twolink"][:5] == ["twolink", "2", "2", "tip", "rfel_pin"]
    assert lines["panda"][:5] == ["panda", "7", "7", "panda_hand_tcp", "example-robot-data"]
    assert lines["kinova"][1:3] == ["9", "6"]  # continuous joints: nq != nv


# ---------------------------------------------------------------------- simulate
def test_simulate_prints_metrics_and_writes_npz_csv_html_and_figures(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """`simulate twolink` prints the metrics in mm and writes every requested output."""
    npz, html = tmp_path / "new" / "run.npz", tmp_path / "new" / "sub" / "run.html"
    plots = tmp_path / "figs"  # folders are created when missing
    code, out, err = run(
        capsys,
        "simulate",
        "twolink",
        *SHORT,
        "--save",
        str(npz),
        "--html",
        str(html),
        "--plot",
        str(plots),
    )
    assert code == 0, err
    # no progress bar when stderr is not a terminal; a 0.3 s run only warns that its window
    # is shorter than the circle's period
    assert all(line.startswith("rfel-pin: warning:") for line in err.splitlines()), err
    assert "RobustFEL('twolink'" in out and "scenario    paper:" in out
    assert "RMS Cartesian error [mm]" in out and "torque total variation [N m]" in out
    assert "last period (2 s)" in out
    result = SimulationResult.load(npz)
    assert result.status == "completed" and result.n_samples == 301
    assert result.meta["robot"] == "twolink"
    assert html.read_text(encoding="utf-8").lstrip().lower().startswith("<!doctype html>")
    assert (plots / "fig2.png").stat().st_size > 0 and (plots / "fig3.png").stat().st_size > 0
    for path in (npz, html, plots / "fig2.png"):
        assert f"wrote {path}" in out


def test_simulate_csv_has_a_header_row(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """`--save FILE.csv` writes one header row then one row per sample."""
    path = tmp_path / "run.csv"
    code, _, err = run(
        capsys, "simulate", "twolink", "--controller", "pd", *SHORT, "--save", str(path)
    )
    assert code == 0, err
    with path.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0][0] == "t [s]" and "tau[1] [N m]" in rows[0]
    assert len(rows) == 1 + 301


def test_simulate_passes_gains_and_basis_to_the_controller(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """`--gain` values (numbers, lists, words) and `--basis` reach the constructor."""
    code, out, err = run(
        capsys,
        "simulate",
        "twolink",
        "--controller",
        "fel",
        "--basis",
        "table1-no-phi8",
        "--gain",
        "K_p=1000",
        "--gain",
        "K_v=60,50",
        "--gain",
        "eta=0.5",
        "--gain",
        "theta0=zero",
        *SHORT,
    )
    assert code == 0, err
    line = next(x for x in out.splitlines() if x.startswith("controller"))
    assert "K_p=1000" in line and "K_v=diag([60. 50.])" in line and "eta=0.5" in line
    assert "Table1Basis" in line and ".without(2 columns)" in line  # phi_8 of both joints


def test_simulate_scenario_switches(capsys: pytest.CaptureFixture[str]) -> None:
    """`--no-friction --no-disturbance` is the paper's ideal case; other arms get relative
    friction and no disturbance by default."""
    code, out, _ = run(
        capsys,
        "simulate",
        "twolink",
        "--no-friction",
        "--no-disturbance",
        "--payload",
        "0.5",
        "--param-error",
        "0.1",
        *SHORT,
    )
    assert code == 0
    assert "scenario    paper-ideal, parameters +-10 %, payload 0.5 kg: 0.3 s" in out
    code, out, _ = run(
        capsys, "simulate", str(REPO / "robots" / "threelink.urdf"), "--dt", "0.002", *SHORT
    )
    assert code == 0
    assert "scenario    relative friction: 0.3 s at dt = 2 ms" in out


def test_simulate_ctrl_c_saves_the_partial_result(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Ctrl-C mid-run: exit 130, say so, and save the samples simulated so far."""

    pressed: list[float] = []

    def interrupt(self: ProgressBar, fraction: float) -> None:
        if fraction > 0.5 and not pressed:  # one Ctrl-C, half way through
            pressed.append(fraction)
            raise KeyboardInterrupt

    monkeypatch.setattr(ProgressBar, "__call__", interrupt)
    path = tmp_path / "partial.npz"
    code, out, err = run(capsys, "simulate", "twolink", *SHORT, "--save", str(path))
    assert code == 130
    # a run this short also warns that its metrics cover the whole run, not a period
    lines = [line for line in err.splitlines() if "trajectory's period" not in line]
    assert lines[0].startswith("rfel-pin: interrupted at t = ") and "partial result saved" in err
    assert "Traceback" not in err
    result = SimulationResult.load(path)
    assert result.status == "interrupted" and 150 < result.n_samples < 301


def test_simulate_divergence_exits_1_and_keeps_the_partial_result(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A diverged run still prints and saves what it has, and exits 1."""
    monkeypatch.setattr(sys.modules["rfel_pin.simulation.divergence"], "DIVERGENCE_MARGIN", 1e-4)
    path = tmp_path / "diverged.npz"
    code, out, err = run(capsys, "simulate", "twolink", *SHORT, "--save", str(path))
    assert code == 1
    assert "status      diverged" in out
    assert err.startswith("rfel-pin: simulation diverged at step") and err.count("\n") == 1
    assert SimulationResult.load(path).status == "diverged"


def test_simulate_viz_without_a_server_warns_in_one_line_and_runs_on(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """`--viz` on a Meshcat server that does not answer: one warning line, the run goes on."""
    code, out, err = run(
        capsys, "simulate", "twolink", "--viz", "--zmq-url", "tcp://127.0.0.1:9", *SHORT
    )
    assert code == 0
    assert "status      completed" in out
    lines = [line for line in err.splitlines() if "trajectory's period" not in line]
    assert lines == [lines[0]] and lines[0].startswith(
        "rfel-pin: warning: Meshcat live view switched off"
    )


# ---------------------------------------------------------------------- compare
def test_compare_runs_every_controller_and_writes_table_and_figure(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """`compare` prints one row per controller and writes Markdown, CSV and the figure."""
    out_dir = tmp_path / "cmp" / "new"  # created on demand
    code, out, err = run(capsys, "compare", "twolink", *SHORT, "--out", str(out_dir))
    assert code == 0, err
    for name in CONTROLLERS:
        assert any(line.startswith(name + " ") for line in out.splitlines()), name
    assert files_in(out_dir) == ["compare.csv", "compare.md", "comparison.png", "comparison.svg"]
    with (out_dir / "compare.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [r["controller"] for r in rows] == list(CONTROLLERS)
    assert all(r["status"] == "completed" for r in rows)
    assert all(np.isfinite(float(r["RMS cart last [mm]"])) for r in rows)
    assert (out_dir / "compare.md").read_text().startswith("| controller |")


# ---------------------------------------------------------------------- paper
@pytest.fixture(scope="module")
def paper_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, str, Path]:
    """`rfel-pin paper --quick` once for the module (4 s runs instead of 10 s)."""
    out_dir = tmp_path_factory.mktemp("paper") / "out"
    cap = pytest.MonkeyPatch()
    import io

    buf = io.StringIO()
    cap.setattr(sys, "stdout", buf)
    try:
        code = cli.main(["paper", "--out", str(out_dir), "--quick", "--quiet"])
    finally:
        cap.undo()
    return code, buf.getvalue(), out_dir


def test_paper_prints_the_table_and_writes_figures_table_and_replay(
    paper_run: tuple[int, str, Path],
) -> None:
    """`paper` prints the comparison table and writes Fig. 2, Fig. 3, the table, the replay."""
    code, out, out_dir = paper_run
    assert code == 0
    assert "| controller | basis |" in out and "phi_8 omitted" in out
    assert "RobustFEL (Thm 1)" in out
    for name in ("fig2.png", "fig3.png", "table.md", "table.csv", "replay.html"):
        assert (out_dir / name).stat().st_size > 0, name
        assert f"wrote {out_dir / name}" in out
    with (out_dir / "table.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert {r["condition"] for r in rows} == {"ideal", "friction + disturbance"}
    assert "done in" in out


# ---------------------------------------------------------------------- help
@pytest.mark.parametrize("command", ["robots", "simulate", "compare", "paper"])
def test_every_subcommand_has_help_with_an_example(
    capsys: pytest.CaptureFixture[str], command: str
) -> None:
    """`COMMAND --help` exits 0 and shows an example line of that command."""
    code, out, _ = run(capsys, command, "--help")
    assert code == 0
    assert "example" in out and f"rfel-pin {command}" in out


def test_top_level_help_lists_the_subcommands(capsys: pytest.CaptureFixture[str]) -> None:
    """`--help` names every subcommand; no subcommand is a one-line usage error."""
    code, out, _ = run(capsys, "--help")
    assert code == 0
    for command in ("robots", "simulate", "compare", "paper"):
        assert command in out
    code, _, err = run(capsys)
    assert code == 2 and err.startswith("rfel-pin: error:") and err.count("\n") == 1


# ---------------------------------------------------------------------- errors
def _bad_urdf(tmp: Path) -> str:
    path = tmp / "broken.urdf"
    path.write_text("<robot name='x'><link name='a'></robot")
    return str(path)


def _file_as_folder(tmp: Path) -> str:
    (tmp / "plain").write_text("not a folder")
    return str(tmp / "plain" / "sub" / "run.npz")


ERROR_CASES = {
    "unknown robot": (lambda t: ["simulate", "nosuch"], "'nosuch'"),
    "unknown controller": (lambda t: ["simulate", "twolink", "--controller", "lqr"], "'lqr'"),
    "missing URDF": (lambda t: ["simulate", str(t / "none.urdf")], "none.urdf"),
    "unreadable URDF": (lambda t: ["simulate", _bad_urdf(t)], "broken.urdf"),
    "negative dt": (lambda t: ["simulate", "twolink", "--dt", "-1"], "--dt"),
    "non-numeric duration": (lambda t: ["simulate", "twolink", "--duration", "x"], "--duration"),
    "param error >= 1": (lambda t: ["compare", "twolink", "--param-error", "1.5"], "--param-error"),
    "gain without =": (lambda t: ["simulate", "twolink", "--gain", "K_D"], "'K_D'"),
    "unknown gain": (lambda t: ["simulate", "twolink", "--gain", "Kd=5"], "'Kd'"),
    "non-numeric gain": (lambda t: ["simulate", "twolink", "--gain", "K_D=fast"], "K_D"),
    "negative gain": (lambda t: ["simulate", "twolink", "--gain", "K_D=-5"], "K_D"),
    "basis on pd": (
        lambda t: ["simulate", "twolink", "--controller", "pd", "--basis", "table1"],
        "--basis",
    ),
    "table1 on 3 DOF": (lambda t: ["simulate", "threelink", "--basis", "table1"], "threelink"),
    "bad save suffix": (lambda t: ["simulate", "twolink", "--save", str(t / "r.txt")], "r.txt"),
    "unwritable save folder": (
        lambda t: ["simulate", "twolink", "--save", _file_as_folder(t)],
        "plain",
    ),
    "unwritable plot folder": (
        lambda t: ["simulate", "twolink", "--plot", _file_as_folder(t)],
        "plain",
    ),
    "bad html suffix": (lambda t: ["simulate", "twolink", "--html", str(t / "r.png")], "r.png"),
    "unwritable compare folder": (
        lambda t: ["compare", "twolink", "--out", _file_as_folder(t)],
        "plain",
    ),
    "unwritable paper folder": (lambda t: ["paper", "--out", _file_as_folder(t)], "plain"),
    "duration below two periods": (
        lambda t: ["simulate", "twolink", "--duration", "0.001"],
        "--duration",
    ),
}


@pytest.mark.parametrize("case", list(ERROR_CASES))
def test_user_errors_exit_2_with_one_line_and_write_nothing(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, case: str
) -> None:
    """A bad input exits 2 with `rfel-pin: error: ...` naming it, no traceback, no file."""
    make_argv, named = ERROR_CASES[case]
    argv = make_argv(tmp_path)
    if argv[0] == "simulate" and "--save" not in argv:
        argv += ["--save", str(tmp_path / "x.npz")]
    before = files_in(tmp_path)
    code, out, err = run(capsys, *argv)
    assert code == 2, (out, err)
    assert err.startswith("rfel-pin: error: ") and err.count("\n") == 1, err
    assert named in err
    assert "Traceback" not in err
    assert files_in(tmp_path) == before  # no partial output (nor the extra --save file)


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_output_folder_is_refused_before_the_run(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """A folder without write permission is an error before anything runs."""
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        code, _, err = run(capsys, "simulate", "twolink", "--save", str(locked / "r.npz"))
    finally:
        locked.chmod(0o700)
    assert code == 2 and "is not writable" in err and files_in(locked) == []


def test_errors_in_a_real_process_have_no_traceback() -> None:
    """`python -m rfel_pin` exits 2 with one line on stderr (C++ parser noise held back)."""
    proc = subprocess.run(
        [sys.executable, "-m", "rfel_pin", "simulate", "nosuch"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert proc.stderr.startswith("rfel-pin: error: unknown robot 'nosuch'")
    assert proc.stderr.count("\n") == 1 and proc.stdout == ""


# ---------------------------------------------------------------------- extension hook
def test_extension_modules_add_subcommands(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A module listed in `EXTENSIONS` with `register(subparsers)` adds its subcommand."""
    (tmp_path / "fake_ext.py").write_text(
        "def register(sub):\n"
        "    p = sub.add_parser('hello', help='say hello')\n"
        "    p.add_argument('--name', default='world')\n"
        "    p.set_defaults(func=lambda args: print('hello', args.name) or 0)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(commands, "EXTENSIONS", ("fake_ext", "no_such_extension_module"))
    code, out, _ = run(capsys, "hello", "--name", "arm")
    assert code == 0 and out == "hello arm\n"


# ---------------------------------------------------------------------- progress
def test_progress_bar_draws_when_enabled_and_is_silent_otherwise(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """An enabled bar reaches 100 %; a disabled one (stderr not a terminal) prints nothing."""
    with ProgressBar("run", enabled=True, delay=0.0) as bar:
        for i in range(11):
            bar.part(1, 2)(i / 10)  # the second half of the work
        bar(0.2)  # going backwards is ignored
        assert bar.fraction == 1.0
    assert "run:" in capsys.readouterr().err
    with ProgressBar("run") as bar:  # stderr is captured: not a terminal
        bar(0.5)
        bar(1.0)
    assert capsys.readouterr().err == ""


# ---------------------------------------------------------------------- controller names
@pytest.mark.parametrize(("short", "cls"), list(CONTROLLERS.items()))
def test_controller_option_takes_the_short_or_the_class_name(short: str, cls: type) -> None:
    """`--controller` maps a class name (`RobustFEL`) to its short name (`robust_fel`) and
    keeps a short name; a class name in the wrong case is refused, naming both spellings."""
    assert controller_name(cls.__name__) == short
    assert controller_name(short) == short
    with pytest.raises(argparse.ArgumentTypeError, match=rf"{short} \({cls.__name__}\)"):
        controller_name(cls.__name__.lower() + "x")


def test_simulate_by_class_name_runs_that_controller(capsys: pytest.CaptureFixture[str]) -> None:
    """`simulate twolink --controller RobustFEL` builds the same controller as `robust_fel`."""
    lines = []
    for name in ("RobustFEL", "robust_fel"):
        code, out, err = run(capsys, "simulate", "twolink", "--controller", name, *SHORT)
        assert code == 0, err
        lines.append(next(x for x in out.splitlines() if x.startswith("controller")))
    assert lines[0] == lines[1] and lines[0].startswith("controller  RobustFEL('twolink'")
    code, _, err = run(capsys, "sweep", "twolink", "--controller", "Robustfel")
    assert code == 2 and "unknown controller 'Robustfel'" in err and err.count("\n") == 1


# ---------------------------------------------------------------------- one default scenario
def test_cli_and_sweep_use_the_same_default_scenario() -> None:
    """Without options, `rfel-pin sweep/simulate ARM` and `rfel_pin.sweep.sweep(ARM)` run the
    same plant: the paper's for twolink; for another arm relative friction (F_v = 1.0 m_i,
    F_c = 0.75 m_i), exact parameters and no disturbance, 10 s at 1 ms."""
    from rfel_pin.cli.common import scenario_from_args
    from rfel_pin.exceptions import InvalidInput
    from rfel_pin.simulation import paper_scenario
    from rfel_pin.simulation.scenario import default_scenario
    from rfel_pin.sweep import build_trials

    parser = commands.build_parser()
    for arm in ("twolink", "threelink"):
        robot = load_robot(arm)
        for command in ("sweep", "simulate", "compare"):
            cli_scenario = scenario_from_args(parser.parse_args([command, arm]), robot)
            assert build_trials(arm)[0].scenario == cli_scenario, (arm, command)
    assert build_trials("twolink")[0].scenario == paper_scenario()
    other = build_trials("threelink")[0].scenario
    assert (other.parameter_error, other.disturbance, other.payload) == (0.0, "none", 0.0)
    assert other.friction_relative and (other.friction_v, other.friction_c) == (1.0, 0.75)
    assert (other.dt, other.duration) == (1e-3, 10.0)
    by_path = default_scenario(str(REPO / "robots" / "twolink.urdf"))
    assert default_scenario("twolink") == by_path == paper_scenario()
    with pytest.raises(InvalidInput, match="default_scenario"):
        default_scenario(2)  # type: ignore[arg-type]


# ---------------------------------------------------------------------- tables
ROWS = [["pd", 18.63712, float("nan"), "completed"], ["robust_fel", 0.17449, 1234.56, "x"]]


def test_text_table_aligns_and_rounds_by_magnitude() -> None:
    """Numbers right-aligned with 3/2/1/0 decimals below 10/100/1000/above, NaN as '-'."""
    assert tables.text(["name", "err", "tv", "status"], ROWS) == (
        "name          err    tv  status\n"
        "----------  -----  ----  ---------\n"
        "pd          18.64     -  completed\n"
        "robust_fel  0.174  1235  x"
    )
    assert [tables.display(v) for v in (1.23456, 12.3456, 123.456, 1234.56)] == [
        "1.235",
        "12.35",
        "123.5",
        "1235",
    ]


def test_markdown_and_csv_tables() -> None:
    """Markdown: header, rule, rows; CSV: floats to 6 digits (or in full), numpy to plain."""
    assert tables.markdown(["a", "b"], [[1.5, "x"]]) == "| a | b |\n|---|---|\n| 1.500 | x |"
    text = tables.csv_text(["a", "b"], [[np.float64(1.0 / 3.0), np.array([1, 2])]])
    assert text == 'a,b\r\n0.333333,"[1, 2]"\r\n'
    full = tables.csv_text(["a"], [[1.0 / 3.0]], float_format=None, lineterminator="\n")
    assert float(full.splitlines()[1]) == 1.0 / 3.0


# ---------------------------------------------------------------------- run_controllers
def test_run_controllers_builds_every_controller_before_the_first_run(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A bad argument of the last controller fails before any simulation starts."""
    from rfel_pin import comparison
    from rfel_pin.exceptions import UnknownName
    from rfel_pin.simulation import paper_scenario

    def no_simulation(*args: object, **kwargs: object) -> None:
        raise AssertionError("a simulation started before every controller was built")

    monkeypatch.setattr(comparison, "simulate", no_simulation)
    runs = [*comparison.every_controller(), comparison.ControllerRun("bad", "pd", (("Kd", 1),))]
    with pytest.raises(UnknownName, match="Kd"):
        comparison.run_controllers(load_robot("twolink"), paper_scenario(), runs)


def test_run_controllers_serial_equals_parallel_and_stops_after_ctrl_c() -> None:
    """Two worker processes give the serial results exactly; serially, a run interrupted
    by Ctrl-C is the last one started."""
    from rfel_pin import comparison
    from rfel_pin.simulation import paper_scenario

    robot, scenario = load_robot("twolink"), paper_scenario().with_(duration=0.1)
    runs = comparison.every_controller()
    serial = comparison.run_controllers(robot, scenario, runs)
    parallel = comparison.run_controllers(robot, scenario, runs, n_jobs=2)
    assert list(serial) == list(parallel) == list(CONTROLLERS)
    for name in CONTROLLERS:
        np.testing.assert_array_equal(serial[name].tau, parallel[name].tau)
        assert serial[name].status == "completed"

    pressed: list[float] = []

    def ctrl_c(fraction: float) -> None:
        if 0.25 < fraction < 0.35 and not pressed:  # once, half way through the second run
            pressed.append(fraction)
            raise KeyboardInterrupt

    stopped = comparison.run_controllers(robot, scenario, runs, progress=ctrl_c)
    assert [r.status for r in stopped.values()] == ["completed", "interrupted"]


# ---------------------------------------------------------------------- module lines
AREA = [
    *sorted((REPO / "rfel_pin" / "cli").glob("*.py")),
    *sorted((REPO / "rfel_pin" / "sweep").glob("*.py")),
    *sorted((REPO / "rfel_pin" / "viz").glob("*.py")),
    *(REPO / "rfel_pin" / f"{m}.py" for m in ("paper", "comparison", "tables")),
]


def _private_imports(path: Path) -> list[str]:
    """``from X import _name`` (``_name`` not a module) and ``module._name`` in ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found, modules = [], set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            modules |= {(a.asname or a.name).split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            folder = path.parent
            for _ in range(max(node.level - 1, 0)):
                folder = folder.parent
            for a in node.names:
                target = folder / (node.module or "").replace(".", "/") / a.name
                is_module = target.with_suffix(".py").exists() or target.is_dir()
                if a.name.startswith("_") and not a.name.startswith("__") and not is_module:
                    found.append(f"{path.name}:{node.lineno} imports {a.name}")
                modules.add(a.asname or a.name)
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in modules
            and node.attr.startswith("_")
            and not node.attr.startswith("__")
        ):
            found.append(f"{path.name}:{node.lineno} uses {node.value.id}.{node.attr}")
    return found


def test_cli_sweep_viz_modules_are_short_and_import_no_private_names() -> None:
    """Every module of cli/, sweep/, viz/, paper, comparison and tables has < 500 lines and
    imports no private name of another module."""
    assert len(AREA) > 20
    for path in AREA:
        assert len(path.read_text(encoding="utf-8").splitlines()) < 500, path
        assert _private_imports(path) == [], path


# ---------------------------------------------------------------------------- sweep: the study
def test_cli_sweep_compares_controllers_with_set_scenario_fields(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """`--grid controller=...` runs each controller, `--set` reaches every trial's plant (the
    CSV equals the library sweep on the same scenario written out), and several `--metric`
    names give one summary column each; no numeric grid key, so no figure."""
    from rfel_pin.simulation import paper_scenario
    from rfel_pin.sweep import sweep

    code, out, err = run(
        capsys,
        *("sweep", "twolink", "--grid", "controller=RobustFEL,pd", "--grid", "sensing=encoder16"),
        *("--set", "friction_v=0.5", "--set", "friction_c=0", "--no-disturbance"),
        *("--duration", "0.3", "--backend", "serial", "--quiet", "--out", str(tmp_path)),
        *("--metric", "rms_joint_true_last,command_tv_per_step"),
    )
    assert code == 0, err
    assert "| median rms_joint_true_last | median command_tv_per_step |" in out
    assert "friction_v=0.5" in out and "no figure" in out
    with open(tmp_path / "sweep.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    study = paper_scenario(disturbance=False).with_(friction_v=0.5, friction_c=0.0)
    expected = sweep(
        "twolink",
        grid={"controller": ["RobustFEL", "pd"], "sensing": ["encoder16"]},
        scenario=study.with_(duration=0.3),
        backend="serial",
    )
    assert [r["controller"] for r in rows] == ["RobustFEL", "pd"]
    for row, ref in zip(rows, expected.rows, strict=True):
        assert float(row["rms_joint_true_last"]) == ref["rms_joint_true_last"]
        assert float(row["command_tv_per_step"]) == ref["command_tv_per_step"]


@pytest.mark.parametrize(
    ("option", "words"),
    [
        (["--metric", "rms_cart_last,nope"], "unknown name 'nope'"),
        (["--set", "nope=1"], "Scenario field"),
        (["--grid", "controller=pd,nope"], "unknown controller 'nope'"),
    ],
)
def test_cli_sweep_bad_metric_set_or_controller_is_a_usage_error(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, option: list[str], words: str
) -> None:
    """A bad --metric name, --set field or controller of the grid exits 2 naming it."""
    code, _, err = run(
        capsys, "sweep", "twolink", "--duration", "0.1", "--out", str(tmp_path), *option
    )
    assert code == 2 and words in err, err
