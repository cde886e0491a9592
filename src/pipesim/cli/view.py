"""``pipesim view``: MuJoCo's interactive viewer on a run being simulated.

The run is described by the same flags as ``pipesim run`` (``--scenario``, ``--controller``,
...; the plant is ``mujoco`` unless typed otherwise) and simulated by
:func:`pipesim.simulate.simulate` as any run, the wall update and the controller in the loop; an
observer hands every control instant to ``mujoco.viewer.launch_passive`` and paces it to
``--speed`` times real time. The viewer's own keys work (space pauses, and the simulation waits
while paused; ``--speed 0.1`` is slow motion). The window closes by itself when the run reaches
its ``--t-end`` (or fails), and the command ends with the run's summary line (exit 0 if the run
is ok, 1 if not); closing the window first ends the run (status interrupted, nothing saved).
Without a display it says so in one line (exit 3).
"""

from __future__ import annotations

import os
import sys
import threading
import time

from pipesim.cli.args import checked, finite_positive
from pipesim.errors import ConfigError

__all__ = ["register", "has_display"]

EXIT_NO_DISPLAY = 3
#: How long to wait for the viewer's window to close after the run [s].
VIEWER_CLOSE_TIMEOUT = 10.0


def has_display() -> bool:
    """Whether a window can be opened: an X11 or Wayland display on Linux (elsewhere: assumed)."""
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


def _paused(viewer) -> bool:
    """Whether the viewer's run/pause toggle (space) is on pause (False where it cannot be read)."""
    try:
        sim = viewer._get_sim()
        return sim is not None and not bool(sim.run)
    except Exception:  # noqa: BLE001 - an older viewer without the toggle: never paused
        return False


class _Pacer:
    """Observer ``(t, plant)``: syncs the viewer and sleeps so simulated time runs at ``speed`` x real time."""

    def __init__(self, viewer, speed: float):
        self.viewer, self.speed = viewer, speed
        self.t0 = None
        self.w0 = 0.0

    def __call__(self, t, plant):
        v = self.viewer
        if not v.is_running():
            raise KeyboardInterrupt        # the window was closed: the run ends as interrupted
        while _paused(v) and v.is_running():   # space in the viewer pauses the run too
            time.sleep(0.02)
            v.sync()
        if self.t0 is None:
            self.t0, self.w0 = t, time.perf_counter()
        ahead = (t - self.t0) / self.speed - (time.perf_counter() - self.w0)
        if ahead > 0:
            time.sleep(ahead)
        v.sync()


def _cmd_view(args) -> int:
    from pipesim.cli.main import spec_from_args

    speed = checked(args.speed, "--speed", float, "a number > 0 (1: real time, 0.1: ten times slower)",
                    finite_positive)
    if args.plant is None and not args.scenario:
        args.plant = "mujoco"
    spec, _typed = spec_from_args(args)
    if spec.plant != "mujoco":
        raise ConfigError(f"pipesim view shows the MuJoCo plant; got --plant {spec.plant}")
    if not has_display():
        print("pipesim: error: pipesim view needs a display (no DISPLAY or WAYLAND_DISPLAY is set); film the run "
              "instead: pipesim run --plant mujoco --out DIR ... && pipesim video DIR", file=sys.stderr)
        return EXIT_NO_DISPLAY
    import mujoco.viewer

    from pipesim.runs.execute import build_run
    from pipesim.simulate import simulate

    built = build_run(spec)
    plant = built.plant
    before = set(threading.enumerate())
    with mujoco.viewer.launch_passive(plant.model, plant.data) as viewer:
        res = simulate(plant, built.controller, built.reference, observers=(_Pacer(viewer, speed),),
                       **built.simulate_kwargs)
    # closing only asks the viewer's (daemon) thread to stop: wait for it, or the interpreter frees the
    # model and data under its last frame at exit (a segmentation fault under Xvfb)
    for thread in set(threading.enumerate()) - before:
        thread.join(timeout=VIEWER_CLOSE_TIMEOUT)
    print(res.summary_line())
    return 0 if res.ok else 1


def register(subparsers) -> None:
    """Add ``view`` to the ``pipesim`` subcommands."""
    from pipesim.cli.main import add_spec_arguments

    p = subparsers.add_parser("view", help="MuJoCo's interactive viewer on a run being simulated (needs a display)",
                              description="Simulate one run (the flags of pipesim run; plant mujoco) with MuJoCo's "
                                          "viewer open: space pauses it, --speed 0.1 is ten times slower than real time.")

    def add(flag, *args, **kwargs):
        if flag == "--plant":   # run's default is analytic; view shows the MuJoCo plant only
            kwargs["help"] = "mujoco (default; a --scenario run's plant must be mujoco too)"
        return p.add_argument(flag, *args, **kwargs)

    add_spec_arguments(add)
    p.add_argument("--speed", default="1", help="simulated seconds per wall second (default 1; 0.1: slow motion)")
    p.set_defaults(func=_cmd_view)
