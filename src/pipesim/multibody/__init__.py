"""The MuJoCo multibody world: the MJCF builder (:mod:`~pipesim.multibody.mjcf`), the native
wall-plane update compiled into ``mj_step`` (:mod:`~pipesim.multibody.native_walls`) and the
loads applied through ``xfrc_applied`` (:mod:`~pipesim.multibody.applied_loads`). The plant that
steps it is :class:`pipesim.plants.mujoco_plant.MujocoPlant`."""
