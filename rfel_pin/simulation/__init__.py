"""Simulation: the plant, disturbances, named scenarios, the loop and its result."""

from .disturbance import Noise, Sinusoids, Step, Sum, paper_disturbance
from .observer import Observer
from .plant import Plant
from .result import SimulationResult
from .scenario import Scenario, paper_scenario, robustness_scenario
from .simulate import simulate

__all__ = [
    "Noise",
    "Observer",
    "Plant",
    "Scenario",
    "SimulationResult",
    "Sinusoids",
    "Step",
    "Sum",
    "paper_disturbance",
    "paper_scenario",
    "robustness_scenario",
    "simulate",
]
