"""The external URDF corpus (docs/urdf_corpus.md, made by benchmarks/urdf_corpus.py): every
URDF tracks the default circle or is refused by a typed error, and a fresh run of a subset
gives the table's rows."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

pytest.importorskip("pybullet_data", reason="the corpus needs pybullet (the test extra)")

ROOT = Path(__file__).resolve().parent.parent
TABLE = ROOT / "docs" / "urdf_corpus.md"


def _corpus_module():  # noqa: ANN202
    spec = importlib.util.spec_from_file_location("urdf_corpus", ROOT / "benchmarks/urdf_corpus.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["urdf_corpus"] = module
    spec.loader.exec_module(module)
    return module


def _table_rows() -> dict[str, list[str]]:
    rows = {}
    for line in TABLE.read_text().splitlines():
        if line.startswith("| ") and not line.startswith(("| URDF", "| ---")):
            cells = [c.strip() for c in line.strip("|").split(" | ")]
            rows[cells[0]] = cells
    return rows


#: URDFs that neither track nor are refused: none since RobustFEL fits its default K_D to the
#: start pose (Baxter's whole tree was one, docs/urdf.md).
KNOWN_FAILURES: set[str] = set()


def test_every_corpus_urdf_tracks_or_is_refused() -> None:
    """Each row of the table either meets the tracking criteria ("tracks") or is a refusal
    naming a typed error, except exactly the known failures; the table covers every URDF of
    the corpus list."""
    corpus = _corpus_module()
    rows = _table_rows()
    assert {e.path for e in corpus.CORPUS} <= set(rows)
    failing = {name for name, cells in rows.items() if cells[-1] not in ("tracks", "refused")}
    assert failing == KNOWN_FAILURES
    for name, cells in rows.items():
        if cells[-1] == "refused":
            assert cells[4].startswith("refused: "), (name, cells)


@pytest.mark.parametrize(
    "path",
    [
        "TwoJointRobot_w_fixedJoints.urdf",
        "double_pendulum_description/urdf/double_pendulum.urdf",
        "baxter_description/urdf/baxter.urdf",
    ],
)
def test_fresh_run_gives_the_tables_row(path: str) -> None:
    """``row()`` of benchmarks/urdf_corpus.py, run now with the table's duration, prints the
    same cells as docs/urdf_corpus.md (a tracked two-joint arm, a refused double pendulum, and
    Baxter's whole 15-joint tree, which tracks: <= 1 mm and <= half computed torque's under
    +-20 % parameters and friction).  Text cells are equal; each figure [mm] is within 0.05 %
    of the table's, the spread seen between releases of Pinocchio and NumPy on the 15-joint
    tree's PD run (16.491 against 16.494 mm), well below what any change of a gain moves."""
    corpus = _corpus_module()
    entry = next(e for e in corpus.CORPUS if e.path == path and e.ee_frame is None)
    expected = _table_rows()[path]
    fresh = corpus.row(entry, duration=10.0)
    if len(fresh) < 9:
        fresh = [*fresh[:4], fresh[4], "", "", "", "refused"]
    assert len(fresh) == len(expected), (fresh, expected)
    for got, want in zip(fresh, expected, strict=True):
        if _is_figure(want) and _is_figure(got):
            assert abs(float(got) - float(want)) <= 5e-4 * abs(float(want)), (got, want, fresh)
        else:
            assert got == want, (fresh, expected)


def _is_figure(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True
