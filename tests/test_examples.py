"""Every script of ``examples/`` runs briefly and headless, in-process through its ``main``."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path
from types import ModuleType

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
HEADLESS = ["--duration", "0.2", "--no-viz"]


def load(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def rms_mm(out: str, label: str) -> float:
    match = re.search(rf"{label}:\s+([0-9.]+) mm", out)
    assert match, f"{label!r} not in output:\n{out}"
    return float(match.group(1))


def test_every_example_is_covered() -> None:
    """Each script in examples/ has a test here and a main() under a __main__ guard."""
    names = sorted(p.stem for p in EXAMPLES.glob("*.py"))
    assert names == ["own_loop", "own_urdf", "panda_circle", "paper_twolink"]
    for name in names:
        text = (EXAMPLES / f"{name}.py").read_text()
        assert 'if __name__ == "__main__":' in text and "def main(argv" in text
        assert "--no-viz" in text and "--duration" in text


def test_paper_twolink(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """The paper scenario prints millimetre errors and writes Fig. 2 and Fig. 3."""
    assert load("paper_twolink").main([*HEADLESS, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("RobustFEL('twolink'")
    assert 0 < rms_mm(out, "RMS Cartesian error, whole run") < 10
    assert (tmp_path / "fig2.png").is_file() and (tmp_path / "fig3.png").is_file()


def test_panda_circle(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """The Panda tracks its default circle within centimetres and writes an HTML replay."""
    html = tmp_path / "panda.html"
    assert load("panda_circle").main([*HEADLESS, "--html", str(html)]) == 0
    out = capsys.readouterr().out
    assert "CircleTrajectory(robot='panda'" in out
    assert 0 < rms_mm(out, "RMS Cartesian error, whole run") < 20
    assert html.stat().st_size > 0


def test_own_urdf_default_and_mixed_joints(capsys: pytest.CaptureFixture[str]) -> None:
    """A URDF loaded by path (the three-link arm) runs; so does one with nq != nv."""
    module = load("own_urdf")
    assert module.main(HEADLESS) == 0
    out = capsys.readouterr().out
    assert "Robot('threelink', nq=3, nv=3, ee_frame='tip'" in out
    assert "joints: joint1, joint2, joint3" in out
    assert 0 < rms_mm(out, "RMS Cartesian error, whole run") < 20
    mixed = str(EXAMPLES.parent / "tests" / "data" / "mixed_joints.urdf")
    assert (
        module.main(["--urdf", mixed, "--ee-frame", "tool", "--duration", "0.02", "--no-viz"]) == 0
    )
    assert "Robot('mixed_joints', nq=6, nv=4" in capsys.readouterr().out


def test_own_loop(capsys: pytest.CaptureFixture[str]) -> None:
    """The hand-written loop calls ctrl.step every period and tracks the circle."""
    assert load("own_loop").main(HEADLESS) == 0
    out = capsys.readouterr().out
    assert "steps: 200," in out
    assert 0 < rms_mm(out, "RMS Cartesian error, whole run") < 10
    assert "rho_hat = " in out


# ---------------------------------------------------------------------- README
README = EXAMPLES.parent / "README.md"


def _code_blocks(text: str) -> list[tuple[str, str]]:
    return re.findall(r"^```(\w*)\n(.*?)^```", text, flags=re.S | re.M)


def test_readme_starts_with_the_install_and_test_commands() -> None:
    """The README opens with the fresh-machine commands, the test one exactly as CI runs it."""
    text = README.read_text(encoding="utf-8")
    first_block = text.index("```")
    assert text[:first_block].strip() == "# rfel_pin"
    lang, code = _code_blocks(text)[0]
    assert code.splitlines() == [
        "python3 -m venv .venv && .venv/bin/pip install -e . && "
        ".venv/bin/rfel-pin paper --out out/paper",
        "python3 -m venv .venv && .venv/bin/pip install -e '.[test]' && "
        ".venv/bin/python -m pytest -q -n auto",
    ]


def test_readme_library_example_runs_in_15_lines(capsys: pytest.CaptureFixture[str]) -> None:
    """The README's Python example has at most 15 lines and runs as written."""
    text = README.read_text(encoding="utf-8")
    code = next(c for lang, c in _code_blocks(text) if lang == "python")
    assert len(code.strip().splitlines()) <= 15
    exec(compile(code, "README.md", "exec"), {})
    assert "RMS error over the last period:" in capsys.readouterr().out


def test_readme_table_is_the_committed_paper_table() -> None:
    """The table shown in the README is docs/paper/table.md, as written by `rfel-pin paper`."""
    text = README.read_text(encoding="utf-8")
    shown = text.split("<!-- paper-table:start -->\n")[1].split("<!-- paper-table:end -->")[0]
    table = (EXAMPLES.parent / "docs" / "paper" / "table.md").read_text(encoding="utf-8")
    assert shown.strip() == table.strip()
    for name in ("fig2.png", "fig3.png"):
        assert (EXAMPLES.parent / "docs" / "paper" / name).stat().st_size > 0
        assert f"(docs/paper/{name})" in text
