"""What the actuator and contact-patch options change (docs/actuators.md): steering growth rates,
the controllers' T_s in the ADAMS study, and the envelope, for Table 3 with and without them.

    PYTHONPATH=src python scripts/actuators_study.py      # docs/actuators_*.csv (~3 min CPU)

Prints the Markdown tables of docs/actuators.md.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from pipesim.params import load_params, with_overrides
from pipesim.plants.mujoco_plant import MujocoPlant
from pipesim.study.actuators import controller_budget, steering_growth, steering_growth_mujoco
from pipesim.study.envelope import envelope_point, hold_run

DOCS = Path(__file__).resolve().parent.parent / "docs"
T3 = load_params("table3")
ACT = load_params("table3_actuated")
_ARM = ("rotor_motor_inertia", "rotor_gear_ratio", "steer_motor_inertia", "steer_gear_ratio")
_LIM = ("rotor_stall_torque", "rotor_no_load_speed", "steer_stall_torque", "steer_no_load_speed")


def variant(label: str, keys) -> "RobotParams":  # noqa: F821
    p = with_overrides(T3, {k: getattr(ACT, k) for k in keys})
    return with_overrides(p, {"name": label})


VARIANTS = {
    "table3": T3,
    "+armature": variant("table3+armature", _ARM),
    "+patch": variant("table3+patch", ("contact_patch_radius",)),
    "+limits": variant("table3+limits", _ARM[1::2] + _LIM),   # gear ratios for the joint-side limits, no inertia
    "table3_actuated": ACT,
}


def fmt(v) -> str:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def write(name: str, rows: list[dict]) -> None:
    with open(DOCS / name, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: fmt(v) for k, v in r.items()})


def growth_table() -> list[dict]:
    rows = []
    for label in ("table3", "+armature", "+patch", "table3_actuated"):
        p = VARIANTS[label]
        sv = MujocoPlant(p, pipe="horizontal", gravity=False).scrub_velocity if p.contact_patch_radius > 0 else None
        for alpha in (0.3, 0.8):
            for omega in (2.0, 5.0, 10.0, 20.0):
                g = steering_growth(p, omega, alpha, scrub_velocity=sv)
                row = {"variant": label, "omega": omega, "alpha": alpha, "m_alpha": g["m_alpha"], "k": g["k"],
                       "c": g["c"], "growth_model": g["growth"], "growth_model_no_scrub": g["growth_no_scrub"],
                       "breakaway": g["breakaway"], "growth_mujoco": math.nan, "mujoco_failure": ""}
                if alpha == 0.3 and omega <= 10.0:
                    m = steering_growth_mujoco(p, omega, alpha)
                    row["growth_mujoco"], row["mujoco_failure"] = m["growth"], m["failure"]
                rows.append(row)
                print("growth", label, omega, alpha, fmt(row["growth_model"]), fmt(row["growth_mujoco"]), flush=True)
    return rows


def budget_table() -> list[dict]:
    rows = []
    for label, p in VARIANTS.items():
        for ctrl in ("smc", "fl"):
            r = controller_budget(p, ctrl)
            r["variant"] = label
            rows.append(r)
            print("budget", label, ctrl, r["status"], fmt(r["Ts_peak"]), fmt(r["Ts_rms"]), fmt(r["phi_err_rms"]), flush=True)
    # the controllers' model with the corrected model's near-dry default creep instead of the plant's
    for ctrl in ("smc", "fl"):
        r = controller_budget(ACT, ctrl, scrub_velocity=0.05)
        r["variant"] = "table3_actuated, model omega_s 0.05"
        rows.append(r)
        print("budget", r["variant"], ctrl, r["status"], fmt(r["Ts_peak"]), fmt(r["alpha_err_rms"]), flush=True)
    return rows


def envelope_table() -> list[dict]:
    rows = []
    for p in (T3, ACT):
        for alpha in (0.3, 0.8):
            for omega in (2.0, 10.0, 20.0):
                r = envelope_point(p, omega, alpha, "vertical", t_end=5.0)
                plant = MujocoPlant(p, pipe="vertical", gravity=True)
                h = hold_run(plant, omega, alpha, 5.0)
                n = len(h["phi_dot"])
                r.update({"phi_dot_end": float(h["phi_dot"][-1]) if n else math.nan,
                          "phi_dot_mean_last_s": float(np.mean(h["phi_dot"][-1000:])) if n else math.nan,
                          "Tm_at_band_edge": getattr(plant, "saturated", [0, 0])[0],
                          "intervals": n})
                r.pop("message")
                rows.append(r)
                print("envelope", p.name, omega, alpha, r["cause"] or "on the wall", fmt(r["failure_time"]),
                      fmt(r["phi_dot_mean_last_s"]), r["Tm_at_band_edge"], flush=True)
    return rows


def markdown(growth, budget, env) -> None:
    print("\n| variant | omega | alpha | m_alpha | growth model (no scrub) | growth model | growth MuJoCo | breakaway |")
    print("|---|---|---|---|---|---|---|---|")
    for r in growth:
        print(f"| {r['variant']} | {r['omega']:g} | {r['alpha']:g} | {r['m_alpha']:.3g} | {r['growth_model_no_scrub']:.3g} | "
              f"{r['growth_model']:.3g} | {fmt(r['growth_mujoco'])}{' ' + r['mujoco_failure'] if r['mujoco_failure'] else ''} | "
              f"{r['breakaway']:.3g} |")
    print("\n| variant | controller | status | T_s peak | T_s RMS | T_m peak | T_m RMS | phi err RMS | alpha err RMS | clipped T_m / T_s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in budget:
        st = r["status"] if r["status"] == "ok" else f"{r['status']} ({r['failure']} at {r['t_last']:.3g} s)"
        print(f"| {r['variant']} | {r['controller'].upper()} | {st} | {r['Ts_peak']:.3g} | {r['Ts_rms']:.3g} | {r['Tm_peak']:.3g} | "
              f"{r['Tm_rms']:.3g} | {r['phi_err_rms']:.3g} | {r['alpha_err_rms']:.3g} | {r['Tm_clipped']} / {r['Ts_clipped']} |")
    print("\n| params | omega | alpha | MuJoCo 5 s hold | phi_dot over the last 1 s | T_m at band edge | z rel RMS | growth measured / creep model |")
    print("|---|---|---|---|---|---|---|---|")
    for r in env:
        hold = "on the wall" if r["on_wall"] else f"{r['cause']} at {r['failure_time']:.3g} s"
        print(f"| {r['params']} | {r['omega']:g} | {r['alpha']:g} | {hold} | {fmt(r['phi_dot_mean_last_s'])} | "
              f"{r['Tm_at_band_edge']} of {r['intervals']} | {fmt(r['z_rrms'])} | {fmt(r['growth_measured'])} / {fmt(r['growth_creep'])} |")


def main() -> None:
    growth = growth_table()
    write("actuators_growth.csv", growth)
    budget = budget_table()
    write("actuators_budget.csv", budget)
    env = envelope_table()
    write("actuators_envelope.csv", env)
    markdown(growth, budget, env)


if __name__ == "__main__":
    main()
