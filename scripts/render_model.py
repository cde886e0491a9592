"""Render the pipesim robot in its vertical pipe (the picture in models/pipesim_robot/).

Run: ``MUJOCO_GL=egl python scripts/render_model.py [--out FILE.png] [--camera overview]``.
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np

from pipesim.params import load_params
from pipesim.multibody.mjcf import models_root
from pipesim.plants.mujoco_plant import MujocoPlant


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(models_root() / "pipesim_robot" / "pipesim_robot.png"))
    ap.add_argument("--camera", default="overview")
    ap.add_argument("--params", default="table1")
    args = ap.parse_args()
    plant = MujocoPlant(load_params(args.params), pipe="vertical")
    plant.reset(np.array([0.4, 0.0, 0.6, 0.0]))
    m, d = plant.model, plant.data
    with mujoco.Renderer(m, height=600, width=800) as r:
        opt = mujoco.MjvOption()
        opt.geomgroup[:] = [1, 1, 1, 0, 0, 0]   # pipe (1) and robot visuals (2); no collision geoms
        r.update_scene(d, camera=args.camera, scene_option=opt)
        img = r.render()
    import matplotlib.pyplot as plt

    plt.imsave(args.out, img)
    print(args.out)


if __name__ == "__main__":
    main()
