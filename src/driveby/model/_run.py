"""How a run is set up and integrated: the run options of the model vocabulary.

One validated object for the start convention, the rigid-road approach and exit, the time
step, gravity, the Newmark parameters and the limits a run may not exceed. The solver
reads it; scenario and sweep files build it from their ``[run]`` table.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Literal

import numpy as np

from ..validation import InputError, choice, non_negative, positive, positive_int
from ._newmark import AVERAGE_ACCELERATION, Newmark
from ._quantity import quantity
from ._vehicles import GRAVITY

__all__ = ["DEFAULT_MEMORY_LIMIT", "DEFAULT_TIME_LIMIT", "RunOptions", "Start"]

Start = Literal["on-bridge", "approach"]

#: Bytes a run may allocate unless told otherwise (``memory_limit``).
DEFAULT_MEMORY_LIMIT = 4e9
#: Seconds a run may be estimated to take unless told otherwise (``time_limit``).
DEFAULT_TIME_LIMIT = 3600.0



@dataclass(frozen=True)
class RunOptions:
    """How a run is set up and integrated (validated on construction).

    Parameters
    ----------
    start : {"on-bridge", "approach"}
        Start convention (module docstring).
    approach_length, exit_length : float
        Rigid road (m) before the bridge for the front vehicle, and after the bridge for
        the rear vehicle (``"approach"`` only).
    dt : float, optional
        Time step (s). Default: [time_step_rule][driveby.time_step_rule], shortened so that a whole
        number of steps spans the run.
    rigid_bridge : bool
        Infinitely stiff bridge: the vehicle is excited by the road alone (Section 5).
    gravity : float
        g (m/s^2).
    newmark : Newmark
        Integration parameters (default constant average acceleration).
    n_modes : int
        Bridge modes of interest for the time-step rule.
    memory_limit : float
        Bytes a run may allocate (default 4 GB); a run estimated to need more is refused
        before anything is allocated.
    time_limit : float
        Seconds a run may be estimated to take (default 3600); a longer one is refused
        before it starts (``time_estimate``).
    """

    start: Start = quantity("", '"on-bridge" or "approach"', default="on-bridge",
                            table="motion", kind=str)
    approach_length: float = quantity("m", "road before the bridge (approach start)",
                                      default=0.0, table="motion")
    exit_length: float = quantity("m", "road after the bridge (approach start)", default=0.0,
                                  table="motion")
    dt: float | None = quantity("s", "time step; left out or 0: driveby's accuracy rule",
                                default=None, table="solver")
    rigid_bridge: bool = quantity("", "a bridge that does not move (the roughness alone)",
                                  default=False, table="solver")
    gravity: float = GRAVITY
    newmark: Newmark = AVERAGE_ACCELERATION
    n_modes: int = 3
    memory_limit: float = DEFAULT_MEMORY_LIMIT
    time_limit: float = DEFAULT_TIME_LIMIT

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "start", choice("start", self.start, ("on-bridge", "approach")))
        set_(self, "approach_length", non_negative("approach_length", self.approach_length))
        set_(self, "exit_length", non_negative("exit_length", self.exit_length))
        if self.start == "on-bridge" and (self.approach_length > 0 or self.exit_length > 0):
            raise InputError("`approach_length` and `exit_length` apply to start='approach' only.")
        if self.dt is not None:
            set_(self, "dt", positive("dt", self.dt))
        if not isinstance(self.rigid_bridge, bool | np.bool_):
            raise InputError(f"`rigid_bridge` must be True or False, got {self.rigid_bridge!r}.")
        set_(self, "gravity", positive("gravity", self.gravity))
        if not isinstance(self.newmark, Newmark):
            raise InputError(f"`newmark` must be a driveby.Newmark, got {self.newmark!r}.")
        set_(self, "n_modes", positive_int("n_modes", self.n_modes))
        set_(self, "memory_limit", positive("memory_limit", self.memory_limit))
        set_(self, "time_limit", positive("time_limit", self.time_limit))

    @classmethod
    def of(cls, options: RunOptions | None, **given) -> RunOptions:
        """A run's options as one object: ``options`` itself, or made from the keywords
        ``given`` (a function's own, e.g. `simulate`'s ``dt=``) when it is None. Both at
        once are refused unless every keyword is at its default (the refusal names it)."""
        if options is None:
            return cls(**given)
        if not isinstance(options, RunOptions):
            raise InputError(f"`options` must be a driveby.RunOptions or None, got "
                             f"{type(options).__name__} {options!r:.60}.")
        defaults = {f.name: f.default for f in fields(cls)}
        for name, value in given.items():
            if value != defaults[name]:
                raise InputError(f"`{name}` and `options` are both given: set {name} in the "
                                 "RunOptions, or leave `options` out.")
        return options
