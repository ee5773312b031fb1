"""What the subcommands of ``rfel-pin`` share: exit codes, messages on stderr, a robot loaded
without the C++ parser's noise, and the scenario and controller their options describe."""

from __future__ import annotations

import argparse
import inspect
import os
import sys
import tempfile
from collections.abc import Sequence
from typing import Any

from ..controllers import Controller
from ..exceptions import InvalidInput, RfelError
from ..robot import Robot
from ..simulation import Scenario

PROG = "rfel-pin"

#: Exit codes: success, a simulation diverged, a user error, interrupted by Ctrl-C.
EXIT_OK, EXIT_DIVERGED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130

#: Constructor arguments that are not gains (set by other options, or not expressible).
NOT_GAINS = frozenset({"dt", "basis", "model_robot"})


# ---------------------------------------------------------------------- messages
def say(message: str) -> None:
    """``rfel-pin: MESSAGE`` on stderr."""
    print(f"{PROG}: {message}", file=sys.stderr)


def fail(message: str) -> int:
    """``rfel-pin: error: MESSAGE`` on one line of stderr; returns :data:`EXIT_USAGE`."""
    print(f"{PROG}: error: {' '.join(message.split())}", file=sys.stderr)
    return EXIT_USAGE


def progress_bar(args: argparse.Namespace, description: str) -> Any:
    """A :class:`~rfel_pin.progress.ProgressBar`, off with ``--quiet``."""
    from ..progress import ProgressBar

    return ProgressBar(description, enabled=False if args.quiet else None)


# ---------------------------------------------------------------------- robot
def load_robot_quietly(spec: str) -> Robot:
    """``load_robot(spec)``, holding back what the C++ URDF parser prints on stderr: on a
    failure the one-line error says it all; on success the text is passed on."""
    from ..loading import load_robot

    with HeldStderr() as held:
        try:
            robot = load_robot(spec)
        except RfelError:
            held.discard()
            raise
    return robot


class HeldStderr:
    """Redirect file descriptor 2 (where C++ libraries write) to a temporary file, and pass
    what was written on at the end unless :meth:`discard` was called."""

    def __init__(self) -> None:
        self._saved: int | None = None
        self._file: Any = None
        self._keep = True

    def __enter__(self) -> HeldStderr:
        try:
            sys.stderr.flush()
            self._file = tempfile.TemporaryFile()
            self._saved = os.dup(2)
            os.dup2(self._file.fileno(), 2)
        except (OSError, ValueError):  # no usable fd 2 (embedded interpreters): no redirect
            self._saved = None
        return self

    def discard(self) -> None:
        """Drop the held text instead of passing it on."""
        self._keep = False

    def __exit__(self, *exc: object) -> None:
        if self._saved is None:
            return
        os.dup2(self._saved, 2)
        os.close(self._saved)
        self._file.seek(0)
        text = self._file.read().decode(errors="replace")
        self._file.close()
        if text and self._keep:
            sys.stderr.write(text)


# ---------------------------------------------------------------------- scenario
def scenario_from_args(args: argparse.Namespace, robot: Robot) -> Scenario:
    """The scenario of the options of :func:`~rfel_pin.cli.arguments.add_scenario_options`:
    :func:`~rfel_pin.simulation.scenario.default_scenario` of ``robot`` with ``--friction``
    / ``--disturbance``, then ``--urdf-dynamics``, ``--dt``, ``--duration``,
    ``--param-error``, ``--payload``, ``--engine`` and ``--sensing``."""
    from ..simulation.scenario import default_scenario

    friction = True if args.friction is None else args.friction
    sc = default_scenario(robot, friction=friction, disturbance=args.disturbance)
    name = sc.name
    urdf_dynamics = getattr(args, "urdf_dynamics", True)
    if not urdf_dynamics and (robot.urdf_damping.any() or robot.urdf_friction.any()):
        name += ", without the URDF's damping and friction"
    if args.param_error:
        name += f", parameters +-{100 * args.param_error:g} %"
    if args.payload:
        name += f", payload {args.payload:g} kg"
    duration = sc.duration if args.duration is None else args.duration
    if duration < 2 * args.dt:
        raise InvalidInput(
            f"--duration {duration:g} s must be at least two control periods (--dt {args.dt:g})"
        )
    if args.engine != "pinocchio":
        name += f", in {args.engine}"
    if args.sensing is not None:
        name += f", {args.sensing} sensing"
    return sc.with_(
        name=name,
        dt=args.dt,
        duration=duration,
        parameter_error=args.param_error,
        payload=args.payload,
        engine=args.engine,
        sensing=args.sensing,
        urdf_dynamics=urdf_dynamics,
    )


def describe_scenario(scenario: Scenario, seed: int) -> str:
    """The ``scenario`` line that ``simulate`` and ``compare`` print."""
    return (
        f"scenario    {scenario.name}: {scenario.duration:g} s at dt = "
        f"{1e3 * scenario.dt:g} ms, seed {seed}"
    )


# ---------------------------------------------------------------------- controller
def accepts_basis(name: str) -> bool:
    """Whether controller ``name`` (a short name) takes a ``basis``."""
    from ..controllers import CONTROLLERS

    return "basis" in inspect.signature(CONTROLLERS[name].__init__).parameters


def build_controller(
    name: str, robot: Robot, dt: float, basis: str | None, gains: Sequence[tuple[str, Any]]
) -> Controller:
    """Build controller ``name`` with ``--gain`` pairs and ``--basis``; a gain it does not
    have, a basis it does not take or a gain of the wrong kind is an :class:`InvalidInput`."""
    from ..controllers import CONTROLLERS, make_controller

    params = inspect.signature(CONTROLLERS[name].__init__).parameters
    valid = [k for k, p in params.items() if p.kind is p.KEYWORD_ONLY and k not in NOT_GAINS]
    kwargs: dict[str, Any] = {}
    for key, value in gains:
        if key not in valid:
            raise InvalidInput(
                f"--gain {key}: {name} has no gain {key!r}; valid: {', '.join(valid)}"
            )
        kwargs[key] = value
    if basis is not None:
        if "basis" not in params:
            learning = ", ".join(k for k in CONTROLLERS if accepts_basis(k))
            raise InvalidInput(
                f"--basis applies to the learning controllers ({learning}), not to {name}"
            )
        kwargs["basis"] = basis
    try:
        return make_controller(name, robot, dt=dt, **kwargs)
    except RfelError:
        raise
    except (TypeError, ValueError) as exc:  # a gain of the wrong kind reaching numpy
        raise InvalidInput(f"{name}: bad --gain value ({exc})") from exc
