"""The ADAMS study (paper Figs. 19-20) with MuJoCo as the plant: SMC against FL, read top to bottom.

Table 3, Eq. 61 over 4 s in a vertical pipe, Eq. 60 drag with the fluid flowing down at 4 m/s,
applied to the MuJoCo plant and unknown to both controllers. ``python scripts/adams_study.py [OUT_DIR]``.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from pipesim.controllers import make_controller  # noqa: E402
from pipesim.loads.laws import make_drag  # noqa: E402
from pipesim.dynamics import make_model  # noqa: E402
from pipesim.params import load_params  # noqa: E402
from pipesim.plants import make_plant  # noqa: E402
from pipesim.references import make_reference  # noqa: E402
from pipesim.simulate import simulate  # noqa: E402

out = Path(sys.argv[1] if len(sys.argv) > 1 else "runs/adams_study_script")

params = load_params("table3")
drag = make_drag("eq60", params, flow_speed=4.0)
reference = make_reference("eq61")

results = {}
for name in ("smc", "fl"):
    plant = make_plant("mujoco", params, pipe="vertical", loads=[drag], control_dt=1e-3)
    controller = make_controller(name, model=make_model("corrected", params, pipe="vertical"))
    results[name] = simulate(plant, controller, reference, t_end=4.0)
    print(f"{name.upper()}: {results[name].summary_line()}")
    results[name].save(out / name, overwrite=True)

fig, axes = plt.subplots(2, 1, sharex=True, figsize=(6, 5), layout="constrained")
for name, res in results.items():
    axes[0].plot(res.t, res.errors()[:, 0], label=name.upper())
    axes[1].plot(res.t, res.errors()[:, 1], label=name.upper())
axes[0].set_ylabel("phi - phi_d [rad]")
axes[1].set_ylabel("alpha - alpha_d [rad]")
axes[1].set_xlabel("time t [s]")
axes[0].legend()
fig.savefig(out / "smc_vs_fl_errors.png")
print(f"results and figure in {out}")
