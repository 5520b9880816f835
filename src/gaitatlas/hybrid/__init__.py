"""The generic hybrid (event-driven) engine: model interface, compiled
DOP853 integrator with event location, trajectories, and a scipy oracle."""

from .compile import load_kernel
from .model import ModelSpec, Parameter, ParameterError
from .simulate import model_spec, simulate
from .status import Outcome
from .trajectory import Event, Trajectory

__all__ = ["Event", "ModelSpec", "Outcome", "Parameter", "ParameterError", "Trajectory",
           "load_kernel", "model_spec", "simulate"]
