"""Exception types of pipesim. Every user-facing error is a :class:`PipesimError`."""

__all__ = [
    "PipesimError", "ParameterError", "ReferenceError_", "ConfigError", "SimulationFailure",
    "MissingDependency", "OutputError", "RunStopped",
]


class PipesimError(Exception):
    """Base class: the command line turns these into a one-line message and exit status 2."""


class ParameterError(PipesimError, ValueError):
    """A parameter set is invalid (non-positive mass, r >= R, unknown key, ...)."""


class ConfigError(PipesimError, ValueError):
    """An option of a run, controller, reference or plant is invalid."""


class ReferenceError_(ConfigError):
    """A reference trajectory is invalid (e.g. it reaches |alpha| >= the singular margin)."""


class SimulationFailure(PipesimError, RuntimeError):
    """A run stopped midway (divergence, loss of wall contact, slip); partial results are kept."""

    def __init__(self, message: str, *, time: float | None = None, cause: str = ""):
        super().__init__(message)
        self.time = time
        self.cause = cause


class RunStopped(SimulationFailure):
    """A plant reached an event the user asked the run to stop on (``stop_on``): the run ends
    there with status ok, the rows so far kept and the event in the manifest (``stopped_on``)."""

    def __init__(self, message: str, *, time: float | None = None, kind: str = ""):
        super().__init__(message, time=time, cause=f"stop_on {kind}")
        self.kind = kind


class MissingDependency(PipesimError, ImportError):
    """An optional package (an extra of the ``pipesim`` distribution) is needed but not installed."""


class OutputError(PipesimError, OSError):
    """Results could not be written (the target appeared meanwhile, disk full, ...); nothing
    half-written is left behind."""
