"""Trajectories: desired joint references ``(q_d, v_d, a_d)`` for the controllers."""

from .base import Trajectory, TrajectoryLike, TrajectorySample
from .circle import CircleTrajectory
from .joint import JointTrajectory

__all__ = [
    "CircleTrajectory",
    "JointTrajectory",
    "Trajectory",
    "TrajectoryLike",
    "TrajectorySample",
]
