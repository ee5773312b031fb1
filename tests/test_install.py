"""A wheel built from the repository works where its user can write nothing.

The wheel is installed into a folder owned by root and made read-only, then used by the
unprivileged user ``nobody`` (uid 65534, dropped to with ``setpriv``) whose HOME does not
exist, from a working directory it cannot write to, with no compile-cache variable set: as
for a system-wide install used by a service account or in a container.
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import tempfile
import textwrap
from collections.abc import Iterator
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

#: uid and gid of ``nobody``.
NOBODY = 65534

#: As ``nobody``: import the installed package, load an arm, build RobustFEL and step it.
SCRIPT = textwrap.dedent(
    """
    import sys
    from pathlib import Path

    import numpy as np

    import rfel_pin
    from rfel_pin import CircleTrajectory, RobustFEL, load_robot

    site = Path(sys.argv[1]).resolve()
    assert site in Path(rfel_pin.__file__).resolve().parents, rfel_pin.__file__
    robot = load_robot("twolink")
    trajectory = CircleTrajectory(robot)
    controller = RobustFEL(robot, dt=1e-3)
    for k in range(5):
        t = k * 1e-3
        sample = trajectory.sample(t)
        controller.step(t, sample.q_d, sample.v_d, sample.q_d, sample.v_d, sample.a_d)
    print("stepped", robot.name, robot.nv)
    """
)


def _as_nobody(
    command: list[str], *, cwd: Path, env: dict[str, str], timeout: float
) -> subprocess.CompletedProcess[str]:
    """Run ``command`` as ``nobody`` (no supplementary groups) and capture its output."""
    drop = ["setpriv", f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups"]
    return subprocess.run(
        drop + command, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )


def _listing(root: Path) -> dict[str, tuple[int, int, int]]:
    """Every path under ``root`` with its mode, size and modification time [ns]."""
    out = {}
    for path in [root, *root.rglob("*")]:
        info = path.lstat()
        out[str(path.relative_to(root))] = (info.st_mode, info.st_size, info.st_mtime_ns)
    return out


def _read_only(root: Path) -> None:
    """Remove every write permission under ``root`` (owner root: ``nobody`` has none anyway)."""
    for path in [*root.rglob("*"), root]:
        if not path.is_symlink():
            path.chmod(stat.S_IMODE(path.lstat().st_mode) & ~0o222)


@pytest.fixture
def world_readable_tmp() -> Iterator[Path]:
    """A temporary folder ``nobody`` can enter (pytest's ``tmp_path`` is private to root)."""
    root = Path(tempfile.mkdtemp(prefix="rfel-install-"))
    root.chmod(0o755)
    yield root
    for path in [root, *root.rglob("*")]:  # give write access back so that it can be removed
        if not path.is_symlink():
            path.chmod(stat.S_IMODE(path.lstat().st_mode) | 0o700)
    shutil.rmtree(root)


@pytest.mark.slow
def test_read_only_install_imports_and_steps_as_an_unprivileged_user(
    world_readable_tmp: Path,
) -> None:
    """From a wheel installed read-only and owned by root, ``nobody`` without a HOME imports
    rfel_pin, loads twolink, builds RobustFEL and steps it; nothing is written under the
    install folder."""
    if os.geteuid() != 0:
        pytest.skip("needs root, to own the install and drop to nobody with setpriv")
    if shutil.which("setpriv") is None:
        pytest.skip("needs setpriv (util-linux) to drop privileges")
    pytest.importorskip("hatchling", reason="pip wheel --no-build-isolation needs hatchling")
    cwd = world_readable_tmp / "cwd"
    cwd.mkdir(mode=0o555)
    env = {"PATH": "/usr/bin:/bin", "HOME": "/nonexistent", "LANG": "C.UTF-8"}
    probe = _as_nobody(
        [sys.executable, "-c", "import numpy, pinocchio"], cwd=cwd, env=env, timeout=120
    )
    if probe.returncode != 0:
        pytest.skip(
            f"nobody cannot run this Python with its packages ({sys.executable}): "
            f"{probe.stderr.strip()[-300:]}"
        )

    wheels, site = world_readable_tmp / "wheels", world_readable_tmp / "site"
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "--no-cache-dir"]
    build = subprocess.run(
        [*pip, "wheel", "--no-deps", "--no-build-isolation", "--no-index", "-w", wheels, REPO],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert build.returncode == 0, build.stderr
    (wheel,) = wheels.glob("rfel_pin-*.whl")
    install = subprocess.run(
        [*pip, "install", "--no-deps", "--no-index", "--target", site, wheel],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert install.returncode == 0, install.stderr
    _read_only(site)
    before = _listing(site)

    run = _as_nobody(
        [sys.executable, "-c", SCRIPT, str(site)],
        cwd=cwd,
        env={**env, "PYTHONPATH": str(site)},
        timeout=300,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    assert run.stdout.strip() == "stepped twolink 2"
    assert _listing(site) == before
