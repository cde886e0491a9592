"""The plant interface shared by the analytic and the MuJoCo plants.

A plant advances over one control interval with the input held constant (zero-order hold).
The closed-loop runner (:mod:`pipesim.simulate`) owns the loop, the control rate and the
recording; plants own their integration between samples.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Callable, Mapping

import numpy as np

__all__ = ["Plant", "PLANT_CHANNELS", "ChannelRecorder"]

#: Channels every plant reports in :meth:`Plant.channels` besides the state.
PLANT_CHANNELS = ("z", "z_dot", "drag_force")


class ChannelRecorder(ABC):
    """Records a plant's further channels during a run at almost no cost per control interval.

    ``sample()`` replaces :meth:`Plant.sample` in the loop: it returns the same values and appends
    the raw values the channels derive from (one copy of a few hundred bytes) to a buffer.
    :meth:`channels` turns the buffer into the channels after the loop, with numpy. ``units``
    names every channel (in column order) with its unit.
    """

    units: Mapping[str, str]
    sample: Callable[[], tuple]

    @abstractmethod
    def channels(self, m: int, x: np.ndarray, z_dot: np.ndarray, u: np.ndarray) -> dict[str, np.ndarray]:
        """The channels (each (m,)) at the first ``m`` sampled instants, given the recorded state
        ``x`` (m, 4), ``z_dot`` (m,) and inputs ``u`` (m, 2) of the same instants."""


class Plant(ABC):
    """Abstract plant.

    State ``x = (phi, phi_dot, alpha, alpha_dot)`` [rad, rad/s, rad, rad/s], input
    ``u = (T_m, T_s)`` [N m]. ``control_dt`` [s] is the length of one :meth:`step`.
    """

    name: str = "abstract"
    control_dt: float

    @abstractmethod
    def reset(self, x0: np.ndarray, *, z0: float = 0.0, t0: float = 0.0) -> None:
        """Put the plant in state ``x0`` (4,) at axial position ``z0`` [m] and time ``t0`` [s]."""

    @abstractmethod
    def step(self, u: np.ndarray) -> None:
        """Advance one control interval with ``u`` (2,) held. Raises
        :class:`~pipesim.errors.SimulationFailure` (with ``time`` and ``cause``) if the run fails."""

    @property
    @abstractmethod
    def t(self) -> float:
        """Current time [s]."""

    @property
    @abstractmethod
    def state(self) -> np.ndarray:
        """Current state (4,) as a new array."""

    @abstractmethod
    def channels(self) -> dict[str, float]:
        """Other measured quantities at the current time: at least ``z`` [m], ``z_dot`` [m/s] and
        ``drag_force`` [N, along +z]; plants may add more (e.g. wheel normal forces)."""

    def sample(self) -> tuple[tuple[float, float, float, float], float, float, float]:
        """``(x, z, z_dot, drag_force)`` at the current time: the state as four floats and the
        :data:`PLANT_CHANNELS`, what the closed-loop runner records at every control instant.

        The default reads :attr:`state` and :meth:`channels`; plants override it with a cheaper
        read of the same values (it runs once per control interval).
        """
        ch = self.channels()
        return tuple(self.state.tolist()), ch["z"], ch["z_dot"], ch["drag_force"]

    def recorder(self) -> ChannelRecorder | None:
        """A fresh :class:`ChannelRecorder` of the channels this plant reports beyond
        :data:`PLANT_CHANNELS`, or None (the default: there are none)."""
        return None

    def describe(self) -> dict:
        """Options of this plant, for manifests."""
        return {"plant": self.name, "control_dt": self.control_dt}
