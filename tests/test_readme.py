"""The README's library example runs as printed and says what it claims."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


def test_readme_library_example_runs(capsys) -> None:
    """The first Python block of README.md runs, is at most 15 lines, and prints an error
    within the paper scenario's target (<= 0.2 mm)."""
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    code = blocks[0]
    assert len(code.strip().splitlines()) <= 15
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out
    mm = float(re.search(r"([0-9.]+) mm", out).group(1))
    assert 0 < mm <= 0.2
