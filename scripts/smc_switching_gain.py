"""Why SMC's error on the ADAMS study jumps with the axle friction (docs/robustness.md): the
sliding mode rejects a matched disturbance only while its acceleration stays below the switching
gain eta1, and the rotor's dry friction on MuJoCo, which the internal model's tanh law does not
hold, is such a disturbance of up to ``D = T_f,max |sin(alpha)| / m_phi(alpha)`` [rad/s^2].

    PYTHONPATH=src python scripts/smc_switching_gain.py     # ~10 s of CPU

Prints two Markdown tables: the Monte Carlo's SMC members (pipesim/data/robustness, nothing
simulated) binned by ``D`` at the reference's start (alpha_d(0) = 0.09 rad, where the reference
speed is near zero and the error arises), and the ADAMS study's SMC on MuJoCo (Table 3, Eq. 60
drag at 4 m/s, 4 s) at the chosen values with the switching gain eta1 raised from Table 2's 60.
"""

from __future__ import annotations

import csv
import math
from importlib import resources

import numpy as np

from pipesim.controllers import make_controller
from pipesim.dynamics import make_model
from pipesim.loads.laws import make_drag
from pipesim.params import load_params, with_overrides
from pipesim.plants.mujoco_plant import MujocoPlant
from pipesim.references import make_reference
from pipesim.simulate import simulate

T3 = load_params("table3")
ALPHA0 = 0.09                  # alpha_d(0) of Eq. 61 [rad]
PHID0 = 0.05                   # phi_d'(0) [rad/s]
EDGES = (0, 45, 55, 60, 65, 75, 90, 120, 200, math.inf)   # [rad/s^2]


def disturbance(params) -> float:
    """``T_f,max |sin(alpha)| / m_phi`` [rad/s^2] at the reference's start."""
    m = make_model("corrected", params, pipe="vertical")
    m_phi = float(m.mass(np.array([0.0, PHID0, ALPHA0, 0.0]))[0])
    return params.axle_friction_torque_max * abs(math.sin(ALPHA0)) / m_phi


def monte_carlo_table() -> list[str]:
    path = resources.files("pipesim.data.robustness") / "montecarlo_adams.csv"
    with path.open(newline="", encoding="utf-8") as fh:
        rows = [r for r in csv.DictReader(fh) if r["variant"] == "smc" and r["status"] == "ok"]
    d = np.array([disturbance(with_overrides(T3, {k[4:]: float(v) for k, v in r.items() if k.startswith("set.")}))
                  for r in rows])
    err = np.array([float(r["phi_err_rms"]) for r in rows])
    out = ["| D = T_f sin(alpha_d(0)) / m_phi [rad/s^2] | members | median SMC RMS phi error [rad] |",
           "| --- | --- | --- |"]
    for lo, hi in zip(EDGES[:-1], EDGES[1:]):
        sel = (d >= lo) & (d < hi)
        if sel.any():
            label = f"{lo:g}-{hi:g}" if math.isfinite(hi) else f">= {lo:g}"
            out.append(f"| {label} | {int(sel.sum())} | {np.median(err[sel]):.2g} |")
    from scipy.stats import spearmanr

    rho_d = spearmanr(d, err).correlation
    rho_t = spearmanr([with_overrides(T3, {k[4:]: float(v) for k, v in r.items() if k.startswith("set.")})
                       .axle_friction_torque_max for r in rows], err).correlation
    out.append("")
    out.append(f"Spearman correlation of the error with D {rho_d:.4f}, with T_f,max alone {rho_t:.4f} "
               f"({len(rows)} finished SMC members).")
    return out


def eta_table(etas=(60.0, 80.0, 90.0, 100.0, 120.0, 200.0)) -> list[str]:
    ref = make_reference("eq61")
    out = [f"Chosen values: D = {disturbance(T3):.1f} rad/s^2.", "",
           "| eta1 [rad/s^2] | status | RMS phi error [rad] | max abs phi error [rad] | max abs T_m [N m] |",
           "| --- | --- | --- | --- | --- |"]
    for eta1 in etas:
        plant = MujocoPlant(T3, pipe="vertical", loads=[make_drag("eq60", T3, flow_speed=4.0)])
        ctrl = make_controller("smc", model=make_model("corrected", T3, pipe="vertical"), eta=(eta1, 20.0))
        r = simulate(plant, ctrl, ref, t_end=4.0)
        e = r.x[:, 0] - r.ref[:, 0]
        status = "ok" if r.ok else f"{r.failure_cause} at {r.failure_time:.3g} s"
        out.append(f"| {eta1:g} | {status} | {math.sqrt(float(np.mean(e ** 2))):.2g} | {float(np.abs(e).max()):.2g} "
                   f"| {float(np.abs(r.u[:, 0]).max()):.3g} |")
    return out


def main() -> None:
    print("\n".join(monte_carlo_table()))
    print()
    print("\n".join(eta_table()))


if __name__ == "__main__":
    main()
