"""rfel_pin: robust feedback-error learning (RFEL) control of any URDF robot arm.

The controller of the paper is a PD loop whose torque trains an online-learned model of the
robot's dynamics, plus a robust term with a self-tuning bound (Theorem 1).  Pinocchio gives
``M``, ``C``, ``g`` and the joint-torque regressor of any URDF, which serves as the basis.
"""

from .bases import Basis, PinocchioBasis, Table1Basis
from .controllers import FEL, PD, AdaptiveFEL, ComputedTorque, Controller, RobustFEL
from .exceptions import (
    ControllerDiverged,
    Diverged,
    FloatingBaseError,
    FrameNotFound,
    InvalidGain,
    InvalidInput,
    JointNotFound,
    MissingDependency,
    NonFiniteInput,
    RfelError,
    RobotFileNotFound,
    RobotLoadError,
    ShapeError,
    SimulationDiverged,
    UncontrollableModel,
    UnknownName,
    UnknownRobot,
    UnreachableTrajectory,
)
from .loading import list_robots, load_robot
from .loop import Loop
from .robot import Robot
from .simulation import Plant, Scenario, SimulationResult, paper_scenario, simulate
from .trajectories import CircleTrajectory, JointTrajectory, Trajectory, TrajectoryLike

__version__ = "0.1.0"

__all__ = [
    "Loop",
    "FEL",
    "PD",
    "AdaptiveFEL",
    "Basis",
    "CircleTrajectory",
    "ComputedTorque",
    "Controller",
    "JointTrajectory",
    "Plant",
    "RobustFEL",
    "Scenario",
    "SimulationResult",
    "Trajectory",
    "TrajectoryLike",
    "paper_scenario",
    "simulate",
    "ControllerDiverged",
    "Diverged",
    "FloatingBaseError",
    "FrameNotFound",
    "InvalidGain",
    "InvalidInput",
    "JointNotFound",
    "MissingDependency",
    "NonFiniteInput",
    "PinocchioBasis",
    "RfelError",
    "Robot",
    "RobotFileNotFound",
    "RobotLoadError",
    "ShapeError",
    "SimulationDiverged",
    "Table1Basis",
    "UnknownName",
    "UncontrollableModel",
    "UnknownRobot",
    "UnreachableTrajectory",
    "__version__",
    "list_robots",
    "load_robot",
]
