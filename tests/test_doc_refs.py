"""The documents' cross-references resolve.

* Every section citation ``§N`` / ``§N.M`` in docs/, README.md, robots/README.md, rfel_pin/,
  tests/ and benchmarks/ names an existing numbered heading (``## 9. ...``,
  ``### 9.3 ...``) of the document it cites: the ``.md`` file written just before it
  (``docs/sensing.md §5``, ``[docs/math.md](math.md), §9.12``, ``docs/math.md §9.13, §9.14
  and §10``), and docs/math.md when none is.
* Every ``tests/test_*.py`` and ``benchmarks/*.py`` path cited in docs/ and README.md exists.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MATH = ROOT / "docs" / "math.md"

#: Sections of docs/math.md that another change rewrites; their own citations are checked
#: once it lands (empty this then).
PENDING: set[str] = set()

CITATION = re.compile(r"§\s?(\d+(?:\.\d+)?)")
#: What may stand between a document's name and its §-citation: separators, "and", other
#: §-citations of the same document (``docs/math.md §9.13, §9.14 and §10``).
BETWEEN = re.compile(r"(?:[\s,;]|and\b|-|–|§\s?\d+(?:\.\d+)?)*$")
DOCUMENT = re.compile(r"([\w./-]+\.md)\)?$")
HEADING = re.compile(r"^#{2,6}\s+(\d+(?:\.\d+)?)[.\s]", re.M)
PATH = re.compile(r"\b(tests/test_\w+\.py|benchmarks/\w+\.py)\b")


def _sources() -> list[Path]:
    files = [ROOT / "README.md", ROOT / "robots" / "README.md"]
    files += sorted((ROOT / "docs").rglob("*.md"))
    for folder in ("rfel_pin", "tests", "benchmarks"):
        files += sorted((ROOT / folder).rglob("*.py"))
        files += sorted((ROOT / folder).rglob("*.md"))
    return [f for f in files if f.is_file()]


def _headings(doc: Path) -> set[str]:
    return set(HEADING.findall(doc.read_text(encoding="utf-8")))


def _resolve(name: str, source: Path) -> Path | None:
    """The document a citation's ``name`` (``docs/sensing.md``, ``math.md``) points to."""
    for base in (source.parent, ROOT, ROOT / "docs"):
        path = (base / name).resolve()
        if path.is_file():
            return path
    return None


def _math_section(text: str, offset: int) -> str | None:
    """The number of docs/math.md's ``##`` section that ``offset`` falls in."""
    sections = [(m.start(), m.group(1)) for m in re.finditer(r"^## (\d+)\.", text, re.M)]
    inside = [number for start, number in sections if start <= offset]
    return inside[-1] if inside else None


def citations() -> list[tuple[Path, int, str, Path | None]]:
    """Every §-citation: (file, line, section, the document it cites or None if unknown)."""
    found = []
    for source in _sources():
        text = source.read_text(encoding="utf-8")
        for match in CITATION.finditer(text):
            if source == MATH and _math_section(text, match.start()) in PENDING:
                continue
            before = text[: match.start()]
            before = before[: len(before) - len(BETWEEN.search(before).group(0))]
            named = DOCUMENT.search(before)
            doc = _resolve(named.group(1), source) if named else MATH
            line = text.count("\n", 0, match.start()) + 1
            found.append((source, line, match.group(1), doc))
    return found


def test_the_citations_are_found() -> None:
    """The scan sees the citations it is meant to check (a guard for the scan itself)."""
    found = citations()
    cited = {(doc, section) for _, _, section, doc in found}
    assert (MATH, "9.10") in cited  # the LayerCap entry, cited from several files
    assert (ROOT / "docs" / "sensing.md", "5") in cited  # "docs/sensing.md §5"
    assert (ROOT / "docs" / "robustness.md", "3") in cited  # "docs/robustness.md §3"
    assert len(found) > 100


def test_every_section_citation_names_an_existing_heading() -> None:
    headings: dict[Path, set[str]] = {}
    broken = []
    for source, line, section, doc in citations():
        where = f"{source.relative_to(ROOT)}:{line}: §{section}"
        if doc is None:
            broken.append(f"{where} cites a document that does not exist")
            continue
        if doc not in headings:
            headings[doc] = _headings(doc)
        if section not in headings[doc]:
            broken.append(f"{where}: no such heading in {doc.relative_to(ROOT)}")
    assert not broken, "\n".join(broken)


@pytest.mark.parametrize(
    "doc", [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))], ids=lambda p: p.name
)
def test_every_cited_test_and_benchmark_exists(doc: Path) -> None:
    cited = set(PATH.findall(doc.read_text(encoding="utf-8")))
    missing = sorted(path for path in cited if not (ROOT / path).is_file())
    assert not missing, f"{doc.relative_to(ROOT)} cites {missing}"
