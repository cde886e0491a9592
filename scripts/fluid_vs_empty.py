"""Fluid against empty pipe (paper Fig. 16): SMC with and without the flow, read top to bottom.

Table 1, Eqs. 50-51 over 3.5 s, Eq. 60 drag with the fluid flowing down at 3 m/s against no drag.
This script loads the shipped scenario and runs two of its runs through the scenario API.
``python scripts/fluid_vs_empty.py [OUT_DIR]``.
"""

import sys
from pathlib import Path

from pipesim.study import figures
from pipesim.runs import execute
from pipesim.study.scenarios import load_scenario

out = Path(sys.argv[1] if len(sys.argv) > 1 else "runs/fluid_vs_empty_script")

scenario = load_scenario("fluid_vs_empty")
results = {}
for run_id in ("smc_flow_corrected", "smc_empty_corrected"):
    results[run_id] = execute(scenario.run(run_id), metadata={"scenario": scenario.name})
    print(f"{run_id}: {results[run_id].summary_line()}")
    results[run_id].save(out / run_id, overwrite=True)

png = figures.fig_fluid_input(scenario, results, out)
print(f"results in {out}, figure {png}")
