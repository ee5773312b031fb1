"""Shared pieces of the benchmarks: the models of the DOF study, timing, machine description.

Timing rule of every benchmark here: the candidates of one comparison are timed in the same
process, interleaved round by round (so a change of CPU speed or load hits all of them
alike), each round the mean of ``number`` calls; the reported figure is the best round
(``best``) and the median round (``median``).  Ratios are best over best.
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from rfel_pin import Robot, load_robot
from rfel_pin.loading import example_robot_data_dir

#: The models of the DOF study, smallest first.
MODELS = ("twolink", "ur5", "panda", "baxter", "talos")

#: Baxter with the head and the four gripper fingers locked: its two 7-DOF arms.
BAXTER_LOCKED = (
    "head_pan",
    "l_gripper_l_finger_joint",
    "l_gripper_r_finger_joint",
    "r_gripper_l_finger_joint",
    "r_gripper_r_finger_joint",
)


@cache
def model(key: str) -> Robot:
    """Robot ``key`` of :data:`MODELS` (loaded once per process).

    ``baxter`` is ``baxter.urdf`` with :data:`BAXTER_LOCKED` locked (14 DOF, tool frame
    ``left_gripper_base_link``); ``talos`` is ``talos_reduced.urdf`` loaded without a root
    joint, so fixed at the pelvis (32 DOF: legs, torso, arms, grippers, head; tool frame
    ``gripper_left_base_link``).  The others come from the registry.
    """
    robots = example_robot_data_dir() / "robots"
    if key == "baxter":
        return load_robot(
            robots / "baxter_description/urdf/baxter.urdf",
            locked_joints=BAXTER_LOCKED,
            ee_frame="left_gripper_base_link",
        )
    if key == "talos":
        return load_robot(
            robots / "talos_data/robots/talos_reduced.urdf",
            locked_joints=[],
            ee_frame="gripper_left_base_link",
        )
    return load_robot(key)


def random_state(robot: Robot, seed: int = 0) -> dict[str, np.ndarray]:
    """A seeded state and reference: ``q``, ``q_d`` within the limits, small velocities."""
    rng = np.random.default_rng(seed)
    q = robot.random_configuration(rng)
    q_d = robot.random_configuration(rng)
    v, v_d, a_d, v_r, a_r = rng.normal(size=(5, robot.nv)) * 0.1
    return {"q": q, "q_d": q_d, "v": v, "v_d": v_d, "a_d": a_d, "v_r": v_r, "a_r": a_r}


def measure(
    calls: Mapping[str, Callable[[], Any]], *, number: int, rounds: int
) -> dict[str, dict[str, float]]:
    """Time each call [us per call], interleaved round by round; best and median rounds."""
    for fn in calls.values():
        fn()  # warm up caches and any lazy allocation
    per: dict[str, list[float]] = {k: [] for k in calls}
    clock = time.perf_counter
    for _ in range(rounds):
        for name, fn in calls.items():
            t0 = clock()
            for _ in range(number):
                fn()
            per[name].append((clock() - t0) / number * 1e6)
    return {k: {"best": min(v), "median": statistics.median(v)} for k, v in per.items()}


def machine() -> dict[str, str]:
    """CPU model and cores (lscpu), versions, date, and the BLAS core type if set."""
    info = {"cpu": platform.processor() or platform.machine(), "cores": str(os.cpu_count())}
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        fields = dict(
            (k.strip(), v.strip()) for k, v in (line.split(":", 1) for line in out.splitlines())
        )
        info["cpu"] = fields.get("Model name", info["cpu"])
        info["cores"] = (
            f"{fields.get('CPU(s)', '?')} CPUs ({fields.get('Core(s) per socket', '?')} cores "
            f"x {fields.get('Socket(s)', '?')} socket, {fields.get('Thread(s) per core', '?')} "
            f"thread per core)"
        )
        if "Hypervisor vendor" in fields:
            info["cpu"] += f", {fields['Hypervisor vendor']} guest"
    except (OSError, subprocess.CalledProcessError, ValueError):
        pass
    info["python"] = platform.python_version()
    info["numpy"] = np.__version__
    info["pinocchio"] = pin.__version__
    info["date"] = _dt.datetime.now().strftime("%Y-%m-%d %H:%M %Z").strip()
    info["OPENBLAS_CORETYPE"] = os.environ.get("OPENBLAS_CORETYPE", "(unset)")
    info["load average at start"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    info["git"] = _git_head()
    return info


def _git_head() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
            cwd=Path(__file__).resolve().parent,
        )
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            check=True,
            cwd=Path(__file__).resolve().parent,
        ).stdout.strip()
        return out.stdout.strip() + (" (with uncommitted changes)" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "?"


def table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def us(x: float) -> str:
    """A time in microseconds, 3 significant figures."""
    return f"{x:.3g}" if x < 100 else f"{x:.0f}"


def command() -> str:
    """The command line that ran this process (for the results file)."""
    argv = [Path(sys.argv[0]).as_posix(), *sys.argv[1:]]
    return ".venv/bin/python " + " ".join(argv)
