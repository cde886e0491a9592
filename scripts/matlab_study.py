"""The MATLAB study (paper Figs. 7-12): SMC against LQR on Table 1, read top to bottom.

Builds one plant, two controllers and the reference with pipesim's public API, runs both,
plots them on the same axes and saves the results. ``python scripts/matlab_study.py [OUT_DIR]``.
The full study, with every variant and the claims report, is ``pipesim reproduce``.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from pipesim.controllers import make_controller  # noqa: E402
from pipesim.loads.laws import make_disturbance, make_drag  # noqa: E402
from pipesim.dynamics import make_model  # noqa: E402
from pipesim.params import load_params  # noqa: E402
from pipesim.plants import make_plant  # noqa: E402
from pipesim.references import make_reference  # noqa: E402
from pipesim.simulate import simulate  # noqa: E402

out = Path(sys.argv[1] if len(sys.argv) > 1 else "runs/matlab_study_script")

# Table 1, the fluid flowing down at 3 m/s (Eq. 60 drag) and d(t) = sin t (Eq. 59)
params = load_params("table1")
loads = [make_drag("eq60", params, flow_speed=3.0), make_disturbance("sin")]

# Eqs. 50-51; alpha_d reaches pi/2 at 3.96 s, so the horizon stops at 3.5 s
reference = make_reference("eq50")
t_end = 3.5

results = {}
for name, options in {"SMC": ("smc", {}), "LQR (computed gains)": ("lqr", {"gains": "continuous"})}.items():
    plant = make_plant("analytic", params, model="corrected", loads=loads, control_dt=1e-3)
    controller = make_controller(options[0], model=make_model("corrected", params), **options[1])
    results[name] = simulate(plant, controller, reference, t_end=t_end, hold="continuous")
    print(f"{name}: {results[name].summary_line()}")
    results[name].save(out / name.split()[0].lower(), overwrite=True)

fig, axes = plt.subplots(2, 1, sharex=True, figsize=(6, 5), layout="constrained")
for name, res in results.items():
    axes[0].plot(res.t, res.errors()[:, 0], label=name)
    axes[1].plot(res.t, res.u[:, 0], label=name)
axes[0].set_ylabel("phi - phi_d [rad]")
axes[1].set_ylabel("motor torque T_m [N m]")
axes[1].set_xlabel("time t [s]")
axes[0].legend()
fig.savefig(out / "smc_vs_lqr.png")
print(f"results and figure in {out}")
