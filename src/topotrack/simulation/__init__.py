"""The robot simulator (replaces the thesis' MATLAB-Simulink DD&GP blockset): a compiled batch kernel."""

from .engine import compile_kernel, simulate
from .params import FAULTS, FaultModel, SimConfig, fault_model
from .result import SimResult

__all__ = ["simulate", "compile_kernel", "SimConfig", "FaultModel", "FAULTS", "fault_model", "SimResult"]
