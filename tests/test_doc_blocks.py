"""Every ``python`` block of README.md, docs/*.md and robots/README.md runs as printed.

Each block runs verbatim in a fresh interpreter whose working directory is the repository
root, as a reader pasting it into ``python`` there would run it, so a block that drifts from
the API, imports too little or names a file that does not exist fails here.  A block is
skipped only where the Markdown says so right above it, with the reason, as
``<!-- doc-test: skip (opens a browser) -->``.  Other fences (``sh``, ``bash``, ...) are not
run.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: The Markdown files whose python blocks must run.
FILES = ("README.md", *sorted(p.name for p in (ROOT / "docs").glob("*.md")), "robots/README.md")

#: Seconds one block may take (a cold compile cache included).
TIMEOUT = 90.0

_FENCE = re.compile(r"^```python[ \t]*\n(?P<code>.*?)^```[ \t]*$", re.M | re.S)
_MARKER = re.compile(r"<!--\s*doc-test:(?P<body>(?:(?!-->).)*)-->\s*\Z", re.S)
_SKIP = re.compile(r"\s*skip\s*\((?P<reason>[^()]*\S[^()]*)\)\s*")


class Block(NamedTuple):
    """One python block: where it is, its code, and the reason it is skipped (or None)."""

    path: str
    line: int
    code: str
    skip: str | None


def doc_path(name: str) -> str:
    """The repository-relative path of one of :data:`FILES`."""
    return name if "/" in name or name == "README.md" else f"docs/{name}"


def blocks_of(path: str, text: str) -> list[Block]:
    """The python blocks of the Markdown ``text`` of ``path``, in order.

    Raises:
        ValueError: a ``doc-test:`` comment right above a block is not
            ``skip (<reason>)``.
    """
    found = []
    for match in _FENCE.finditer(text):
        line = text.count("\n", 0, match.start()) + 1
        skip = None
        marker = _MARKER.search(text, 0, match.start())
        if marker is not None:
            reason = _SKIP.fullmatch(marker["body"])
            if reason is None:
                raise ValueError(
                    f"{path}:{line}: the doc-test comment above the block must read "
                    f"'<!-- doc-test: skip (reason) -->'; got {marker[0]!r}"
                )
            skip = reason["reason"].strip()
        found.append(Block(path, line, match["code"], skip))
    return found


def all_blocks() -> list[Block]:
    """The python blocks of every file of :data:`FILES`."""
    found = []
    for name in FILES:
        path = doc_path(name)
        found += blocks_of(path, (ROOT / path).read_text(encoding="utf-8"))
    return found


BLOCKS = all_blocks()


@pytest.mark.parametrize("block", BLOCKS, ids=[f"{b.path}:{b.line}" for b in BLOCKS])
def test_block_runs_verbatim(block: Block) -> None:
    """The block exits with status 0 in a fresh interpreter started at the repository root."""
    if block.skip is not None:
        pytest.skip(f"{block.path}:{block.line}: {block.skip}")
    env = dict(os.environ, MPLBACKEND="Agg")  # figures are drawn off-screen
    run = subprocess.run(
        [sys.executable, "-c", block.code],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
    )
    if run.returncode != 0:
        pytest.fail(
            f"{block.path}:{block.line} exited with status {run.returncode}:\n{run.stderr[-3000:]}",
            pytrace=False,
        )


def test_every_python_fence_is_collected() -> None:
    """Each file's opening python fences are all collected, and no other fence is."""
    for name in FILES:
        path = doc_path(name)
        text = (ROOT / path).read_text(encoding="utf-8")
        openings = re.findall(r"^```python[ \t]*$", text, flags=re.M)
        assert len(blocks_of(path, text)) == len(openings), path
    assert not any(b.code.lstrip().startswith(("$", "rfel-pin ", "pip ")) for b in BLOCKS)


def test_skip_needs_a_visible_reason() -> None:
    """A block is skipped only by ``<!-- doc-test: skip (reason) -->`` right above it."""
    code = "```python\nprint(1)\n```\n"
    assert blocks_of("x.md", code)[0].skip is None
    skipped = blocks_of("x.md", f"text\n<!-- doc-test: skip (opens a browser) -->\n{code}")
    assert skipped[0].skip == "opens a browser"
    assert blocks_of("x.md", f"<!-- doc-test: skip (a) -->\nprose\n{code}")[0].skip is None
    for bad in ("<!-- doc-test: skip -->", "<!-- doc-test: skip () -->", "<!-- doc-test: x -->"):
        with pytest.raises(ValueError, match="skip \\(reason\\)"):
            blocks_of("x.md", f"{bad}\n{code}")
