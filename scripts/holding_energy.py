"""Creep while holding and the energy of a free coast on the MuJoCo plant (docs/holding.md).

    PYTHONPATH=src python scripts/holding_energy.py        # writes docs/holding_creep.csv, docs/coast_energy.csv
"""

from __future__ import annotations

import csv
from pathlib import Path

from pipesim.params import load_params
from pipesim.study.holding import coast_energy, holding_creep

DOCS = Path(__file__).resolve().parent.parent / "docs"
ALPHAS = (0.0, 0.3, 0.6, 0.9, 1.2)
IMPRATIOS = (100.0, 1e4)


def main() -> None:
    with open(DOCS / "holding_creep.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["params", "impratio", "alpha_rad", "z_dot_mm_s", "screw_mm_s", "lateral_mm_s", "cpu_s"])
        for name in ("table1", "table3"):
            for imp in IMPRATIOS:
                for alpha in ALPHAS:
                    r = holding_creep(load_params(name), alpha, impratio=imp)
                    w.writerow([name, f"{imp:g}", alpha, f"{r['z_dot'] * 1e3:.5f}", f"{r['screw'] * 1e3:.5f}",
                                f"{r['lateral'] * 1e3:.5f}", f"{r['cpu']:.3f}"])
                    print(name, imp, alpha, f"{r['z_dot'] * 1e3:.4f} mm/s", flush=True)
    with open(DOCS / "coast_energy.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["params", "impratio", "t_s", "energy_ratio", "amplitude_m", "min_normal_force_N",
                    "friction_work_ratio"])
        for name in ("table1", "table3"):
            for imp in IMPRATIOS:
                r = coast_energy(load_params(name), 20.0, 0.6, impratio=imp, every=100)
                for row in zip(r["t"], r["energy"], r["amplitude"], r["min_normal_force"], r["friction_work"]):
                    w.writerow([name, f"{imp:g}", f"{row[0]:.3f}", f"{row[1]:.6f}", f"{row[2]:.3e}",
                                f"{row[3]:.3f}", f"{row[4]:.3e}"])
                print(name, imp, "energy at 2 s", r["energy"][-1], flush=True)


if __name__ == "__main__":
    main()
