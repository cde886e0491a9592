"""The drag plugin: external loads of :mod:`pipesim.loads.laws` applied to a MuJoCo simulation.

Each load answers for the current MuJoCo state (Eq. 60 drag, Eq. 14's torque, Eq. 59's
disturbance; one definition of each, in :mod:`pipesim.loads.laws`):

* its axial force ``F`` [N, along +z = the pipe axis] goes to ``xfrc_applied`` of the stator
  (applied at the stator's centre of mass), so the screw contact carries it as in the pipe;
* its generalized forces ``(Q_phi, Q_alpha)`` [N m] go to ``qfrc_applied`` of the rotor hinge and
  of the differential's input hinge.

The sum of the axial forces is recorded (:attr:`LoadApplier.force`) for the plant's
``drag_force`` channel. The plant calls :meth:`LoadApplier.apply` once per physics step or once
per control interval (its ``load_update`` option); the force is held until the next call.
"""

from __future__ import annotations

from typing import Sequence

from pipesim.loads.laws import Load, NoLoad

__all__ = ["LoadApplier"]


class LoadApplier:
    """Writes the loads' forces into ``MjData`` (see module docstring).

    Parameters
    ----------
    loads : sequence of Load
        The loads; :class:`~pipesim.loads.laws.NoLoad` entries are dropped.
    model : AnalyticModel
        Passed to ``Load.generalized_force`` (Eq. 59 scales by its ``m_phi``); the MuJoCo plant
        passes a :class:`~pipesim.dynamics.corrected.CorrectedModel` of the same parameters.
    stator_body : int
        Body id that receives the axial force.
    rotor_dof, input_dof : int
        ``qvel`` addresses of the rotor hinge and the steering input hinge.
    """

    def __init__(self, loads: Sequence[Load], model, *, stator_body: int, rotor_dof: int, input_dof: int):
        self.loads = [ld for ld in (loads or ()) if not isinstance(ld, NoLoad)]
        self.model = model
        self.stator_body = int(stator_body)
        self.rotor_dof = int(rotor_dof)
        self.input_dof = int(input_dof)
        self.force = 0.0                 #: last applied axial force [N, +z]
        self.generalized = (0.0, 0.0)    #: last applied (Q_phi, Q_alpha) [N m]
        # float evaluators of the loads with a non-trivial method (the others are skipped)
        self._axial = [ld.axial_force_scalar for ld in self.loads
                       if type(ld).axial_force is not Load.axial_force]
        self._generalized = [ld.generalized_force_scalar for ld in self.loads
                             if type(ld).generalized_force is not Load.generalized_force]
        self._axial_only = self._axial[0] if len(self._axial) == 1 and not self._generalized else None
        self._data = self._xfrc = self._qfrc = None   # flat views into the last MjData written
        self._xfrc_adr = 6 * self.stator_body + 2

    @property
    def active(self) -> bool:
        """True if any load is attached."""
        return bool(self.loads)

    def compute(self, t: float, x, z_dot: float) -> tuple[float, float, float]:
        """``(F_axial [N], Q_phi [N m], Q_alpha [N m])`` summed over the loads at ``(t, x, z_dot)``.

        ``x`` is the state (4 floats or an array (4,)), ``z_dot`` [m/s] a float; each load answers
        through its float evaluators (``Load.axial_force_scalar``, ``generalized_force_scalar``).
        """
        f = q_phi = q_alpha = 0.0
        for fa in self._axial:
            f += fa(t, x, z_dot)
        if self._generalized:
            model = self.model
            for fq in self._generalized:
                q = fq(t, x, z_dot, model)
                q_phi += q[0]
                q_alpha += q[1]
        return f, q_phi, q_alpha

    def apply(self, data, t: float, x, z_dot: float) -> float:
        """Compute the loads at ``(t, x (4,), z_dot [m/s])`` and write them into ``data``; returns ``F``."""
        if data is not self._data:   # scalar writes through memoryviews (~20 ns against ~45 ns)
            self._data = data
            self._xfrc, self._qfrc = memoryview(data.xfrc_applied.reshape(-1)), memoryview(data.qfrc_applied)
        if self._axial_only is not None:
            # one axial load (the drag): its generalized forces stay the zeros clear() wrote
            f = self._axial_only(t, x, z_dot)
            self._xfrc[self._xfrc_adr] = f
            self.force = f
            return f
        f, q_phi, q_alpha = self.compute(t, x, z_dot)
        self._xfrc[self._xfrc_adr] = f
        qfrc = self._qfrc
        qfrc[self.rotor_dof] = q_phi
        qfrc[self.input_dof] = q_alpha
        self.force = f
        self.generalized = (q_phi, q_alpha)
        return f

    def clear(self, data) -> None:
        """Remove the applied forces (on reset)."""
        data.xfrc_applied[self.stator_body, :] = 0.0
        data.qfrc_applied[self.rotor_dof] = 0.0
        data.qfrc_applied[self.input_dof] = 0.0
        self.force = 0.0
        self.generalized = (0.0, 0.0)

    def describe(self) -> dict:
        return {"loads": [ld.describe() for ld in self.loads]}
