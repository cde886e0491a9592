"""The robustness study: the Monte Carlo sweep and the one-at-a-time sweeps, their figures, and the
committed results, in one command.

``python scripts/robustness_study.py [RUNS_DIR] [--workers N]`` (default ``runs/robustness``, one
worker) runs, each with ``pipesim sweep ... --resume`` (an interrupted study continues where it
stopped; a finished sweep is not recomputed):

* ``sensitivity_NAME`` for each chosen value (``pipesim sweeps``), into ``RUNS_DIR/sensitivity_NAME``;
* ``montecarlo_adams`` into ``RUNS_DIR/montecarlo_adams``;

then copies the summaries to the package (``src/pipesim/data/sensitivity/``,
``src/pipesim/data/robustness/montecarlo_adams.csv``: what the claims table and the report read)
and draws the report's figures and tables from them into ``docs/robustness/``, with
``docs/robustness/sections.md``, the report's *Robustness* and *Sensitivity* sections with the
figures linked. (``pipesim robustness DIR...`` draws the same from sweep folders.)
"""

import argparse
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from pipesim.study.sensitivity import SENSITIVITY_SWEEPS  # noqa: E402

ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
ap.add_argument("runs", nargs="?", default="runs/robustness")
ap.add_argument("--workers", default="1")
args = ap.parse_args()
runs = Path(args.runs)
docs = ROOT / "docs" / "robustness"
data = ROOT / "src" / "pipesim" / "data"
cli = [sys.executable, "-m", "pipesim"]
env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}


def sweep(name: str) -> None:
    t0 = time.perf_counter()
    subprocess.run(cli + ["sweep", name, "--out", str(runs / name), "--workers", args.workers, "--resume",
                          "--no-progress"], check=True, env=env)
    print(f"  {name}: {time.perf_counter() - t0:.1f} s wall (this session)", flush=True)


for name in SENSITIVITY_SWEEPS:
    sweep(name)
sweep("montecarlo_adams")

(data / "sensitivity").mkdir(exist_ok=True)
(data / "robustness").mkdir(exist_ok=True)
for name in SENSITIVITY_SWEEPS:
    shutil.copyfile(runs / name / "summary.csv", data / "sensitivity" / f"{name}.csv")
shutil.copyfile(runs / "montecarlo_adams" / "summary.csv", data / "robustness" / "montecarlo_adams.csv")

docs.mkdir(parents=True, exist_ok=True)
from pipesim.study.robustness_report import robustness_figures, robustness_markdown  # noqa: E402

figs = robustness_figures(docs)     # from the package's (just copied) summaries, as the report does
md = robustness_markdown(figs, lambda p, alt: f"![{alt}]({Path(p).name})")
(docs / "sections.md").write_text(md + "\n", encoding="utf-8")
print(md)
print(f"-> {docs}")
