"""The argument types of ``rfel-pin``, the scenario options its subcommands share, and the
checks of output paths made before any run.

Each type is a function ``text -> value`` for ``argparse``'s ``type=``; a bad value raises
``argparse.ArgumentTypeError``, which ``argparse`` reports as a one-line usage error naming
the option.
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import InvalidInput


# ---------------------------------------------------------------------- numbers
def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def positive(text: str) -> float:
    """A finite number > 0 (a duration [s], a time step [s])."""
    x = _number(text)
    if not (math.isfinite(x) and x > 0):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return x


def nonnegative(text: str) -> float:
    """A finite number >= 0 (a payload [kg])."""
    x = _number(text)
    if not (math.isfinite(x) and x >= 0):
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return x


def fraction(text: str) -> float:
    """A number in ``[0, 1)`` (a relative parameter error: 0.2 is +-20 %)."""
    x = _number(text)
    if not 0.0 <= x < 1.0:
        raise argparse.ArgumentTypeError(f"expected a fraction in [0, 1), got {text!r}")
    return x


def count(text: str) -> int:
    """An integer >= 1 (trials, worker processes)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return n


# ---------------------------------------------------------------------- controllers and gains
def controller_name(text: str) -> str:
    """A controller by short name (``robust_fel``) or by class name (``RobustFEL``,
    case-sensitive); returns the short name of :data:`~rfel_pin.controllers.CONTROLLERS`."""
    from ..controllers import CONTROLLERS

    if text in CONTROLLERS:
        return text
    for name, cls in CONTROLLERS.items():
        if text == cls.__name__:
            return name
    known = ", ".join(f"{n} ({c.__name__})" for n, c in CONTROLLERS.items())
    raise argparse.ArgumentTypeError(f"unknown controller {text!r}; known: {known}")


def gain_value(text: str) -> Any:
    """The value of a gain: ``"50"`` -> 50.0, ``"20,10"`` -> a vector (one per joint),
    ``"1,0;0,1"`` -> a matrix (rows split by ``;``), ``true`` / ``false`` -> a bool;
    anything else stays a word (``theta0=zero``, ``phi_on=measured``)."""
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    try:
        rows = [[float(x) for x in row.split(",")] for row in text.split(";")]
    except ValueError:
        return text
    if len(rows) == 1:
        return rows[0][0] if len(rows[0]) == 1 else np.array(rows[0])
    if len({len(r) for r in rows}) != 1:
        raise argparse.ArgumentTypeError(f"matrix rows of different lengths in {text!r}")
    return np.array(rows)


def gain(text: str) -> tuple[str, Any]:
    """``KEY=VALUE``: a constructor argument and its :func:`gain_value`."""
    key, sep, value = text.partition("=")
    key, value = key.strip(), value.strip()
    if not sep or not key.isidentifier() or not value:
        raise argparse.ArgumentTypeError(
            f"expected KEY=VALUE (e.g. K_D=50 or Lambda=20,10), got {text!r}"
        )
    return key, gain_value(value)


def grid(text: str) -> tuple[str, list[Any]]:
    """``KEY=V1,V2,...``: a swept value and its list of :func:`gain_value` values."""
    key, sep, values = text.partition("=")
    key = key.strip()
    items = [v.strip() for v in values.split(",")]
    if not sep or not key.isidentifier() or not all(items):
        raise argparse.ArgumentTypeError(f"expected KEY=V1,V2,... (e.g. gamma=10,50), got {text!r}")
    return key, [gain_value(v) for v in items]


def names(choices: tuple[str, ...]) -> Any:
    """The type of a comma-separated list of names, each one of ``choices``."""

    def parse(text: str) -> list[str]:
        items = [t.strip() for t in text.split(",")]
        bad = [t for t in items if t not in choices]
        if bad or not items:
            raise argparse.ArgumentTypeError(
                f"unknown name {bad[0] if bad else text!r}; choose one or more (comma-"
                f"separated) of {', '.join(choices)}"
            )
        return items

    return parse


# ---------------------------------------------------------------------- shared options
def add_scenario_options(p: argparse.ArgumentParser) -> None:
    """The options of ``simulate``, ``compare`` and ``sweep``: robot, timing, plant."""
    from ..bases import BASIS_NAMES
    from ..comparison import TRAJECTORIES
    from ..simulation.plant import ENGINES
    from ..simulation.sensing import PRESETS

    p.add_argument("robot", help="a name of 'rfel-pin robots' or the path of a URDF file")
    p.add_argument(
        "--trajectory",
        choices=TRAJECTORIES,
        default="circle",
        help="what the arm tracks: circle (the paper's for twolink, else a circle where the "
        "arm is well conditioned) or joint (every joint swings about a well-conditioned "
        "posture at 0.5 Hz by at most 0.2 rad: any arm, one joint too; default: circle)",
    )
    p.add_argument(
        "--duration",
        type=positive,
        default=None,
        metavar="S",
        help="simulated time [s] (default: the scenario's, 10 s)",
    )
    p.add_argument(
        "--dt",
        type=positive,
        default=1e-3,
        metavar="S",
        help="control period [s] (default: 0.001)",
    )
    p.add_argument(
        "--basis",
        choices=BASIS_NAMES,
        default=None,
        help="basis of the learning controllers (default: pinocchio)",
    )
    p.add_argument(
        "--friction",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="friction in the plant (default: on)",
    )
    p.add_argument(
        "--disturbance",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="torque disturbance d(t) in the plant (default: on for twolink, the "
        "paper's; off for other arms)",
    )
    p.add_argument(
        "--urdf-dynamics",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="the URDF's joint <dynamics damping friction> in the plant, on either engine "
        "(default: on; --no-urdf-dynamics leaves them out)",
    )
    p.add_argument(
        "--param-error",
        type=fraction,
        default=0.0,
        metavar="FRAC",
        help="seeded per-body error of the plant's inertial parameters (0.2 = +-20%%; default: 0)",
    )
    p.add_argument(
        "--payload",
        type=nonnegative,
        default=0.0,
        metavar="KG",
        help="point mass at the end effector of the plant [kg] (default: 0)",
    )
    p.add_argument(
        "--seed", type=int, default=0, help="seed of the plant's random errors (default: 0)"
    )
    p.add_argument(
        "--engine",
        choices=ENGINES,
        default="pinocchio",
        help="what integrates the plant: Pinocchio's RK4 or the same URDF in MuJoCo "
        "(pip install 'rfel-pin[mujoco]'; default: pinocchio)",
    )
    p.add_argument(
        "--sensing",
        choices=tuple(PRESETS),
        default=None,
        help="sensors and actuators between the plant and the controller: a preset of "
        "docs/sensing.md (default: exact)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def add_controller_option(p: argparse.ArgumentParser, help_text: str) -> None:
    """``--controller NAME``: a short name or a class name (:func:`controller_name`)."""
    from ..controllers import CONTROLLERS

    names = ", ".join(f"{n} ({c.__name__})" for n, c in CONTROLLERS.items())
    p.add_argument(
        "--controller",
        type=controller_name,
        default="robust_fel",
        metavar="NAME",
        help=f"{help_text}: {names}; by short or class name (default: robust_fel)",
    )


# ---------------------------------------------------------------------- output paths
def check_output_dir(path: Path, what: str) -> None:
    """Raise :class:`InvalidInput` unless folder ``path`` exists and is writable, or can be
    created (its nearest existing ancestor is a writable folder).  Creates nothing."""
    probe = path
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise InvalidInput(f"{what} {str(path)!r}: {str(probe)!r} is not a folder")
    try:
        fd, tmp = tempfile.mkstemp(dir=probe, prefix=".rfel-pin-write-test-")
    except OSError as exc:
        raise InvalidInput(
            f"{what} {str(path)!r}: folder {str(probe)!r} is not writable ({exc.strerror})"
        ) from None
    os.close(fd)
    os.unlink(tmp)


def check_output_file(path: Path | None, what: str, suffixes: tuple[str, ...]) -> None:
    """Raise :class:`InvalidInput` unless ``path`` (``None``: no file) ends in one of
    ``suffixes``, is not a folder, and its folder passes :func:`check_output_dir`."""
    if path is None:
        return
    if path.suffix not in suffixes:
        raise InvalidInput(f"{what} {str(path)!r} must end in {' or '.join(suffixes)}")
    if path.is_dir():
        raise InvalidInput(f"{what} {str(path)!r} is a folder, not a file")
    check_output_dir(path.parent, f"folder of {what}")
