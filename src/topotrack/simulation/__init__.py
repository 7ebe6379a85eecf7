"""The robot simulator (replaces the thesis' MATLAB-Simulink DD&GP blockset): a compiled batch kernel.

``SimConfig``, ``FaultModel`` and the fault presets load without numba; ``simulate``, ``World``,
``compile_kernel`` and ``SimResult`` load the compiled kernel on first use.
"""

from .params import FAULTS, FaultModel, SimConfig, fault_model

# Imported inside the functions that use them: for start-up time, numba and scipy load only when those functions
# run.

__all__ = ["simulate", "World", "compile_kernel", "SimConfig", "FaultModel", "FAULTS", "fault_model", "SimResult"]


def __getattr__(name: str):
    # the kernel (numba) is imported only when a simulation is asked for
    if name in ("simulate", "World", "compile_kernel"):
        from . import engine

        return getattr(engine, name)
    if name == "SimResult":
        from .result import SimResult

        return SimResult
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
