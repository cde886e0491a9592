"""pipesim: MuJoCo and analytic plants for controllers of a steerable screw-drive in-pipe robot."""

from pipesim.params import RobotParams, load_params, with_overrides

__version__ = "0.1.0"
__all__ = ["RobotParams", "load_params", "with_overrides", "__version__"]
