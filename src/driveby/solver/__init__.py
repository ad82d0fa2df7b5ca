"""The VBI solver: a typed system assembled once, integrated by a compiled step loop.

- [assemble][driveby.solver.assemble] → [VBISystem][driveby.solver.VBISystem]: the model
  of a run without its road (``_system.py``), its time step by the accuracy rule
  (``_time_step.py``);
- [simulate][driveby.simulate]: one road (``_simulate.py``);
  [simulate_batch][driveby.simulate_batch]: many roads as multiple right-hand sides
  (``_batch.py``); [simulate_passes][driveby.solver.simulate_passes]: passes of their
  own speeds and stiffness on one spatial grid (``_passes.py``); the results
  (``_response.py``); the two excitation sources of Section 5 taken apart by two runs
  (``_sources.py``);
- the step algebra, written once (``_steps.py``), and its thin loops (``_kernel.py``,
  ``_batch_kernel.py``, ``_modal_kernel.py``, ``_passes_kernel.py``); BLAS thread
  control (``_threads.py``).
"""

from ..model import RunOptions, Start
from ._batch import KEEPABLE, simulate_batch
from ._modes import MODAL_LIMIT
from ._passes import PassesResult, pass_step, simulate_passes
from ._response import BatchResult, Crossing, SimulationResult, VehicleResponse
from ._simulate import run, simulate
from ._sources import SourceSeparation, separate_sources
from ._system import StepMatrices, VBISystem, assemble, check_memory
from ._threads import single_threaded_blas
from ._time_step import TimeStepRule, time_step_rule

__all__ = [
    "KEEPABLE",
    "MODAL_LIMIT",
    "BatchResult",
    "Crossing",
    "PassesResult",
    "RunOptions",
    "SimulationResult",
    "SourceSeparation",
    "Start",
    "StepMatrices",
    "TimeStepRule",
    "VBISystem",
    "VehicleResponse",
    "assemble",
    "check_memory",
    "pass_step",
    "run",
    "separate_sources",
    "simulate",
    "simulate_batch",
    "simulate_passes",
    "single_threaded_blas",
    "time_step_rule",
]
