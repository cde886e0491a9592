"""Term-by-term size of the differences between the paper's model and the corrected one.

:func:`errata_table` evaluates, at one state, every term of Eqs. 13-16 that differs from the
corrected model and returns rows ready to print; ``docs/errata.md`` quotes its output
(``python scripts/errata_table.py``). Typical states are the references at t = 2 s:
Eqs. 50-51 for Table 1, Eq. 61 for Table 3 (:data:`TYPICAL_STATES`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipesim.loads.laws import Eq14Drag, Eq60Drag
from pipesim.dynamics import CorrectedModel, PaperModel
from pipesim.params import RobotParams

__all__ = ["ErratumRow", "errata_table", "TYPICAL_STATES", "format_table"]


def _eq61_state(t: float) -> tuple[float, float, float, float]:
    phi = -0.1 * t**4 + 0.48 * t**3 - 0.25 * t**2 + 0.05 * t - 0.002
    phid = -0.4 * t**3 + 1.44 * t**2 - 0.5 * t + 0.05
    a = 0.06 * t**2 - 0.01 * t + 0.09
    ad = 0.12 * t - 0.01
    return phi, phid, a, ad


#: (phi, phi_dot, alpha, alpha_dot) of the study's reference at t = 2 s, per parameter set.
TYPICAL_STATES = {
    "table1": (0.35 * 4, 0.7 * 2, 0.1 * 4, 0.2 * 2),  # Eqs. 50-51 at t = 2 s
    "table3": _eq61_state(2.0),                        # Eq. 61 at t = 2 s
}


@dataclass(frozen=True)
class ErratumRow:
    """One term: where, what, the paper's value, the corrected value, the unit."""

    equation: str
    term: str
    paper: float
    corrected: float
    unit: str

    @property
    def ratio(self) -> float:
        return self.paper / self.corrected if self.corrected != 0 else math.inf


def errata_table(params: RobotParams, x: tuple[float, float, float, float]) -> list[ErratumRow]:
    """Rows of paper-versus-corrected terms at state ``x`` for a vertical pipe (the paper's case)."""
    xa = np.asarray(x, dtype=float)
    _, phid, a, ad = (float(v) for v in xa)
    paper = PaperModel(params)
    corr = CorrectedModel(params)
    p = params
    R = p.pipe_radius
    t, sec2 = math.tan(a), 1.0 / math.cos(a) ** 2
    g = paper.axial_gravity
    rows: list[ErratumRow] = []
    mp, mc = paper.mass(xa), corr.mass(xa)
    rows.append(ErratumRow("Eqs. 8-9, 14", "inertia about the pipe axis m_phi(alpha)", mp[0], mc[0], "kg m^2"))
    rows.append(ErratumRow("Eqs. 8, 15", "steering inertia m_alpha", mp[1], mc[1], "kg m^2"))
    rows.append(ErratumRow(
        "Eq. 14 (Eqs. 6-11)", "alpha_dot phi_dot torque: 2 R^2 alpha_M tan sec^2 vs C(alpha)",
        2 * R**2 * p.paper_alpha_M * t * sec2 * ad * phid,
        # only the C(alpha) term of h_phi depends on alpha_dot
        float(corr.bias(xa)[0] - corr.bias(xa * [1, 1, 1, 0])[0]), "N m"))
    rows.append(ErratumRow(
        "Eq. 15", "phi_dot^2 steering torque: R^2 alpha_M tan sec^2 phid^2 vs wheel gyroscopic term",
        p.paper_alpha_M * R**2 * t * sec2 * phid**2,
        p.n_wheels * phid**2 * math.sin(a) * (p.wheel_diametral_inertia * math.cos(a)
                                              - p.wheel_spin_inertia * corr.axle_rate_factor(a)),
        "N m"))
    rows.append(ErratumRow(
        "Eq. 14", "gravity: +lambda R g sec^2 alpha_dot (N m/s, not a torque) vs -R tan M g",
        p.paper_lambda * R * g * sec2 * ad, -R * t * p.translating_mass * g, "N m"))
    rows.append(ErratumRow(
        "Eq. 15", "gravity on steering: -lambda R g sec^2 phi_dot vs none (wall forces act on the leg axis)",
        -p.paper_lambda * R * g * sec2 * phid, 0.0, "N m"))
    rows.append(ErratumRow(
        "Eq. 13", "axle friction at phi_dot = -|phi_dot| (the paper's sign does not follow the motion)",
        -p.axle_friction_torque_max * math.sin(a),
        float(-corr.axle_friction(np.array([0.0, -abs(phid), a, 0.0])) * 1.0), "N m"))
    zdot = R * t * phid
    drag14 = float(Eq14Drag(p).generalized_force(0.0, xa, zdot, paper)[0])
    f60 = float(Eq60Drag(p).axial_force(0.0, xa, zdot))
    rows.append(ErratumRow(
        "Eq. 14 vs Eq. 60", "drag torque on phi: Eq. 14's form vs R tan(alpha) x Eq. 60 force",
        drag14, R * t * f60, "N m"))
    # accelerations of the whole models with the corrected model's hold-still input
    u = corr.inverse_dynamics(xa, np.zeros(2))
    acc_p, acc_c = paper.accel(xa, u), corr.accel(xa, u)
    rows.append(ErratumRow("Eq. 16", "phi_ddot under the input that holds the corrected model's rates",
                           acc_p[0], acc_c[0], "rad/s^2"))
    rows.append(ErratumRow("Eq. 16", "alpha_ddot under the same input", acc_p[1], acc_c[1], "rad/s^2"))
    return rows


def format_table(rows: list[ErratumRow]) -> str:
    """Markdown table of :func:`errata_table` rows."""
    out = ["| equation | term | paper | corrected | unit |", "|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r.equation} | {r.term} | {r.paper:.4g} | {r.corrected:.4g} | {r.unit} |")
    return "\n".join(out)
