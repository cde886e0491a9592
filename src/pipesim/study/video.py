"""Offscreen videos of MuJoCo runs: EGL rendering, H.264 MP4, a camera that follows the robot.

How frames are taken. The run is executed by :func:`pipesim.simulate.simulate` as any other,
with an observer (:class:`_Filmer`, called at every control instant) that renders the plant's
own ``model``/``data`` (``MujocoPlant.model``, ``MujocoPlant.data``) whenever simulated time
passes the next frame instant ``t0 + k / fps``: one frame every ``1/fps`` s of
*simulated* time, at control-interval resolution (the frame shows the state at the first control
instant at or after ``k / fps``), never wall time. The default camera tracks the stator from the
pipe's cut-away side (the model's own ``stator_tracking`` camera can be chosen instead). Under each
image a strip shows ``t``, ``phi``, ``alpha`` and the tracking errors. The MP4 is written to a
temporary file beside ``out`` and renamed once complete; a failure or an interruption removes it.

GL backend. ``MUJOCO_GL`` is set to ``egl`` when unset, before ``mujoco`` is imported here. If
mujoco was already imported without a backend choice (it then picks GLFW, which needs a display)
and no display exists, the EGL context class is installed in its place. If no context can be
created, :class:`NoGLBackend` (a :class:`~pipesim.errors.PipesimError`) says so; nothing else in
pipesim needs GL.
"""

from __future__ import annotations

import math
import os
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from pipesim.errors import ConfigError, PipesimError  # noqa: E402
from pipesim.extras import require  # noqa: E402

__all__ = ["NoGLBackend", "VideoInfo", "render_run", "render_saved", "render_scenario", "check_gl", "check_packages",
           "expected_frames"]

STRIP_FRACTION = 0.24  # height of the text strip relative to the image
#: Wall marks drawn into each frame (visual only, never in the model): a ring every RING_SPACING
#: [m] within RING_SPAN [m] of the stator, every fifth darker, and an axial line every 30 degrees,
#: on the half of the wall the cut-away shell keeps, so motion along the pipe is visible.
RING_SPACING, RING_SPAN = 0.01, 0.3
#: Fewest frames a video of a short (failed) run gets: below it, one frame per control interval.
MIN_FRAMES = 12
#: Largest frame width or height [px]: 8K fits; Mesa's and most GPUs' framebuffers stop at 8192-16384.
MAX_VIDEO_SIZE = 8192
CUTAWAY_DISTANCE_PER_RADIUS = 4.0  # distance of the "cutaway" camera from the stator, in pipe radii


class NoGLBackend(PipesimError):
    """No OpenGL backend could create an offscreen context (EGL, or what MUJOCO_GL names)."""


@dataclass(frozen=True)
class VideoInfo:
    """What :func:`render_run` wrote: path (None if frames were only returned), frame count, fps, size."""

    path: Path | None
    frames: int
    fps: float
    width: int
    height: int
    result: object
    images: list | None = None


def expected_frames(t_end: float, fps: float) -> int:
    """Frames of a ``t_end`` s run at ``fps``: instants ``k / fps`` for ``k = 0 .. floor(t_end fps)``."""
    return int(math.floor(t_end * fps + 1e-9)) + 1


_GL_BACKENDS = ("egl", "osmesa", "glfw")


def _ensure_backend() -> None:
    try:
        import mujoco  # noqa: F401
        from mujoco.rendering.classic import gl_context
    except RuntimeError as exc:       # mujoco refuses an unknown MUJOCO_GL when its GL module loads
        raise NoGLBackend(f"no OpenGL backend: MUJOCO_GL={os.environ.get('MUJOCO_GL')!r} is not one of "
                          f"{', '.join(_GL_BACKENDS)} ({' '.join(str(exc).split())})") from None

    chosen = getattr(gl_context, "_MUJOCO_GL", None)
    if chosen == "" and sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
        try:
            from mujoco.egl import GLContext

            gl_context.GLContext = GLContext
        except Exception as exc:  # noqa: BLE001 - reported below
            raise NoGLBackend(f"no OpenGL backend: mujoco was imported before MUJOCO_GL was set and EGL is "
                              f"unavailable ({exc})") from None


def _make_renderer(model, width: int, height: int):
    import mujoco

    _ensure_backend()
    model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), width)
    model.vis.global_.offheight = max(int(model.vis.global_.offheight), height)
    try:
        with warnings.catch_warnings():       # GLFW warns once per failed call before it raises
            warnings.simplefilter("ignore")
            return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:  # noqa: BLE001 - any GL failure means no backend
        raise NoGLBackend(f"no OpenGL backend for offscreen rendering (MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}): "
                          f"{type(exc).__name__}: {' '.join(str(exc).split())}") from None


def camera_names(model) -> list[str]:
    """Cameras a video can use: ``cutaway`` and the model's own named cameras."""
    return ["cutaway"] + [model.camera(i).name for i in range(model.ncam) if model.camera(i).name]


def check_packages() -> None:
    """Raise :class:`~pipesim.errors.MissingDependency` unless the ``video`` extra is installed
    (trimesh for the pipe shell in the picture, imageio-ffmpeg for the MP4 encoder)."""
    require("trimesh", "a video (the pipe shell in the picture)")
    require("imageio_ffmpeg", "a video (the MP4 encoder)")


def check_gl() -> None:
    """Raise :class:`NoGLBackend` unless an offscreen context can be made (renders one tiny frame)."""
    import mujoco

    m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='0.1'/></worldbody></mujoco>")
    r = _make_renderer(m, 32, 32)
    d = mujoco.MjData(m)
    r.update_scene(d)
    r.render()
    r.close()


def _strip(width: int, height: int, lines: list[str]) -> np.ndarray:
    from PIL import Image, ImageDraw, ImageFont

    img = Image.new("RGB", (width, height), (20, 20, 28))
    draw = ImageDraw.Draw(img)
    size = max(7, int(min(height / (len(lines) + 0.6), width / 30.0)))
    while True:   # the largest size at which the widest line fits (a long run label would be cut)
        try:
            font = ImageFont.load_default(size=size)
        except TypeError:  # Pillow < 10.1: one bitmap size
            font = ImageFont.load_default()
            break
        if size <= 7 or max(draw.textlength(ln, font=font) for ln in lines) <= width - 8:
            break
        size -= 1
    y = 2
    for ln in lines:
        draw.text((4, y), ln, fill=(235, 235, 235), font=font)
        y += size
    return np.asarray(img)


class _Filmer:
    """Observer of :func:`~pipesim.simulate.simulate` that renders a frame at every ``1/fps`` s of simulated time."""

    def __init__(self, plant, reference, *, fps: float, width: int, height: int, camera: str, sink, progress=None,
                 label: str = "", marks: bool = True):
        self._plant = plant
        self._reference = reference
        self._label = label
        self._marks = marks
        self._fps = float(fps)
        self._w, self._h = int(width), int(height)
        self._camera = camera
        self._sink = sink
        self._bar = progress
        self._strip_h = max(16, 2 * int(STRIP_FRACTION * height / 2))
        self._renderer = _make_renderer(plant.model, self._w, self._h - self._strip_h)
        self._k = 0
        self._t0: float | None = None
        self._camobj = None
        self.frames = 0

    def _cam(self):
        import mujoco

        from pipesim.multibody.mjcf import model_pipe_radius

        if self._camera != "cutaway":
            return self._camera
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        cam.trackbodyid = int(self._plant.model.body("stator").id)
        cam.distance = CUTAWAY_DISTANCE_PER_RADIUS * model_pipe_radius(self._plant.model)
        # looking along azimuth 135 deg, i.e. from azimuth -45 deg, the middle of the half the shell
        # leaves out: the kept half is the backdrop, the robot in front of it, inside the pipe
        cam.azimuth = 135.0
        cam.elevation = -12.0
        cam.lookat[:] = self._plant.data.xpos[cam.trackbodyid]
        return cam

    def _frame(self):
        p = self._plant
        if self._camobj is None:
            self._camobj = self._cam()
        self._renderer.update_scene(p.data, camera=self._camobj)
        if self._marks:
            _wall_marks(self._renderer.scene, p)
        img = self._renderer.render()
        x = p.state
        t = p.t
        lines = [self._label] if self._label else []
        lines.append(f"t = {t:6.3f} s   z = {p.z:+.4f} m   phi = {x[0]:7.3f} rad   alpha = {x[2]:6.3f} rad")
        if self._reference is not None:
            r = self._reference.sample(t)
            if math.isfinite(r[0]):
                lines.append(f"error  phi {x[0] - r[0]:+.2e} rad   alpha {x[2] - r[3]:+.2e} rad")
        u = p.data.ctrl
        lines.append(f"T_m = {u[0]:+.3f} N m   T_s = {u[1]:+.2e} N m")
        frame = np.concatenate([img, _strip(self._w, self._strip_h, lines)], axis=0)
        self._sink(np.ascontiguousarray(frame))
        self.frames += 1
        if self._bar is not None:
            self._bar.update(1)

    def __call__(self, t: float, _plant) -> None:
        """At control instant ``t`` [s]: the frames whose instants ``t0 + k / fps`` are reached."""
        if self._t0 is None:
            self._t0 = t
        while self._t0 + self._k / self._fps <= t + 1e-9:
            self._frame()
            self._k += 1

    def close(self):
        self._renderer.close()


def _wall_marks(scene, plant) -> None:
    """Rings and axial lines on the pipe wall near the stator, added to the rendered ``scene`` only."""
    import mujoco

    from pipesim.multibody.mjcf import model_pipe_radius

    rho = model_pipe_radius(plant.model) + 0.0008        # just inside the shell's inner face (R + 1 mm)
    zc = float(plant.data.xpos[plant.model.body("stator").id][2])
    az = np.linspace(np.pi / 4 + 0.15, 5 * np.pi / 4 - 0.15, 13)   # the half the shell keeps, centred on 3 pi/4
    pts = np.stack([rho * np.cos(az), rho * np.sin(az)], axis=1)
    k0 = math.ceil((zc - RING_SPAN) / RING_SPACING)
    k1 = math.floor((zc + RING_SPAN) / RING_SPACING)

    def segment(a, b, width, rgba):
        if scene.ngeom >= scene.maxgeom:
            return
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_LINE, np.zeros(3), np.zeros(3), np.zeros(9), rgba)
        mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_LINE, width, a, b)   # lines: width in pixels
        scene.ngeom += 1

    for k in range(k0, k1 + 1):
        z = k * RING_SPACING
        major = k % 5 == 0
        rgba = np.array([0.15, 0.15, 0.2, 1.0] if major else [0.45, 0.45, 0.5, 1.0], dtype=np.float32)
        for j in range(len(pts) - 1):
            segment(np.array([*pts[j], z]), np.array([*pts[j + 1], z]), 2.0 if major else 1.0, rgba)
    for j in range(0, len(pts), 2):
        segment(np.array([*pts[j], k0 * RING_SPACING]), np.array([*pts[j], k1 * RING_SPACING]), 1.0,
                np.array([0.3, 0.3, 0.55, 1.0], dtype=np.float32))


def render_run(spec, out: str | Path | None, *, fps: float = 30.0, width: int = 640, height: int = 480,
               camera: str = "cutaway", progress: bool = True, t_end: float | None = None) -> VideoInfo:
    """Run ``spec`` (a :class:`~pipesim.runs.RunSpec` on the MuJoCo plant) and film it.

    Parameters
    ----------
    spec : RunSpec
        The run; its plant must be ``mujoco``.
    out : path or None
        MP4 file to write (H.264, yuv420p); None returns the frames in ``VideoInfo.images``.
    fps : float
        Frames per second of simulated time (and of the file).
    width, height : int
        Frame size in pixels, even numbers (the bottom ``STRIP_FRACTION`` is the text strip).
    camera : str
        ``"cutaway"`` (default): a camera tracking the stator from the pipe's cut-away side, six pipe
        radii away, slightly above; or the name of a camera of the model (``stator_tracking``,
        ``overview``).
    t_end : float, optional
        Horizon [s] instead of the run's.

    An unusable ``MUJOCO_GL`` raises :class:`NoGLBackend` and an unknown camera
    :class:`~pipesim.errors.ConfigError` before anything is written; if rendering fails midway
    (or is interrupted) the partial MP4 is removed.
    """
    from pipesim.runs import build_run

    check_packages()
    if spec.plant != "mujoco":
        raise ConfigError(f"a video needs a run on the MuJoCo plant; run {spec.id!r} uses plant {spec.plant!r}")
    if spec.inputs_from:
        raise ConfigError(f"run {spec.id!r} replays another run's inputs; film that run instead")
    check_video_size(fps, width, height)
    if t_end is not None:
        spec = spec.replace(t_end=t_end)
    _ensure_backend()                  # an unusable MUJOCO_GL is refused before the run is built
    built = build_run(spec)
    return _film(built.plant, built.controller, built.reference, built.simulate_kwargs, out, fps=fps,
                 frame_fps=fps, width=width, height=height, camera=camera, progress=progress,
                 label=_label(spec, built.params.name), name=spec.id, t_end=spec.t_end)


def _label(spec, params_name: str) -> str:
    """``controller[model] on plant, parameter set`` for the overlay."""
    ctrl = spec.short().split(" on ")[0]
    return f"{spec.label}: {ctrl} on {spec.plant}, {params_name}" if spec.label != spec.id else \
        f"{ctrl} on {spec.plant}, {params_name}"


def _film(plant, controller, reference, simulate_kwargs, out, *, fps, frame_fps, width, height, camera, progress,
          label, name, t_end, overlay_reference=None) -> VideoInfo:
    """Simulate with a :class:`_Filmer` observer taking a frame every ``1 / frame_fps`` s of simulated
    time; write them at ``fps`` into ``out`` (MP4, None: return them)."""
    from pipesim.simulate import simulate

    cameras = camera_names(plant.model)
    if camera not in cameras:
        raise ConfigError(f"camera must be one of {', '.join(cameras)}, got {camera!r}")
    n_expected = expected_frames(t_end, frame_fps)
    images: list | None = [] if out is None else None
    writer = None                      # opened at the first frame: a run that renders nothing writes no file
    tmp: Path | None = None
    if out is not None:
        import tempfile

        imageio_ffmpeg = require("imageio_ffmpeg", "a video (the MP4 encoder)")
        out = Path(out)
        out.parent.mkdir(parents=True, exist_ok=True)

    def sink(frame):
        nonlocal writer, tmp
        if out is None:
            images.append(frame)
            return
        if writer is None:
            fd, name = tempfile.mkstemp(dir=out.parent, prefix=f".{out.stem}.tmp-", suffix=out.suffix)
            os.close(fd)
            tmp = Path(name)
            writer = imageio_ffmpeg.write_frames(str(tmp), (width, height), fps=fps, codec="libx264",
                                                 pix_fmt_out="yuv420p", macro_block_size=2,
                                                 ffmpeg_log_level="error")
            writer.send(None)
        writer.send(frame)

    from tqdm.auto import tqdm

    bar = tqdm(total=n_expected, disable=not progress, unit="frame", desc=f"video {name}", dynamic_ncols=True)
    filmer = None
    try:
        filmer = _Filmer(plant, overlay_reference or reference, fps=frame_fps, width=width, height=height,
                         camera=camera, sink=sink, progress=bar, label=label)
        res = simulate(plant, controller, reference, observers=(filmer,), **simulate_kwargs)
        if res.interrupted:
            raise KeyboardInterrupt
        if writer is not None:
            w, writer = writer, None
            w.close()
            mask = os.umask(0o022)
            os.umask(mask)
            os.chmod(tmp, 0o666 & ~mask)   # as any output file, not mkstemp's owner-only 0600
            os.replace(tmp, out)       # complete: renamed into place (a symbolic link is replaced, not followed)
            tmp = None
    finally:
        bar.close()
        if filmer is not None:
            filmer.close()
        if writer is not None:
            try:
                writer.close()
            except Exception:  # noqa: BLE001 - the file is removed below; the first error is the one to report
                pass
        if tmp is not None:
            tmp.unlink(missing_ok=True)   # no MP4 that looks complete is left by a failed video
    return VideoInfo(path=out, frames=filmer.frames, fps=float(fps), width=width, height=height, result=res,
                     images=images)


class _RecordedReference:
    """The reference rows a run recorded, sampled at control instants (for the overlay's errors)."""

    def __init__(self, t, ref):
        self._t0, self._ref = float(t[0]), np.asarray(ref, dtype=float)
        self._dt = float(t[1] - t[0]) if len(t) > 1 else 1.0

    def sample(self, t):
        k = min(max(int(round((t - self._t0) / self._dt)), 0), len(self._ref) - 1)
        return self._ref[k]


def render_saved(run_dir: str | Path, out: str | Path | None, *, fps: float = 30.0, width: int = 640,
                 height: int = 480, camera: str = "cutaway", progress: bool = True) -> tuple[VideoInfo, str]:
    """Film a saved MuJoCo run from its folder (``results.csv``/``.mat`` and ``manifest.json``).

    The run folder holds the recorded inputs and states but not MuJoCo's full configuration (legs,
    wheels, stator pose), so the plant is rebuilt from the manifest's resolved description
    (``run``: parameters, pipe, loads, control interval, plant options; for a validation step's
    part, such as an obstacle-bypass run, ``plant_run``: the same for the plant it ran on) and the recorded inputs
    are replayed from the recorded initial state under the same zero-order hold: the controller is
    not needed (nor its file), and MuJoCo being deterministic, the replay retraces the run. The
    second value returned says how it went (how far the replayed states are from the recorded
    ones, and whether the video is in slow motion). A run shorter than :data:`MIN_FRAMES` frames at
    ``fps`` gets that many frames (at most one per control interval: a run that failed at 2 ms gets
    each of its instants), played at ``fps``.
    """
    from pipesim.controllers.openloop import OpenLoopReplay
    from pipesim.results import load_result
    from pipesim.runs import RunSpec
    from pipesim.runs.execute import build_params, build_plant

    check_packages()
    check_video_size(fps, width, height)
    res = load_result(run_dir)
    man = res.manifest
    # 'run': a run's own description; 'plant_run': a validation step's part (its controller and
    # reference are the step's own; the description gives the plant it ran on)
    key = "run" if "run" in man else "plant_run" if "plant_run" in man else None
    if key is None:
        raise ConfigError(f"{run_dir}: the manifest has no 'run' description (saved by an older pipesim or by hand); "
                          "film it with pipesim video --scenario, or run it again")
    spec = RunSpec.from_mapping(man[key], where=f"{run_dir}/manifest.json: {key}")
    if spec.plant != "mujoco":
        raise ConfigError(f"a video needs a run on the MuJoCo plant; {run_dir} ran on plant {spec.plant!r}")
    n = len(res.t)
    if n < 1:
        raise ConfigError(f"{run_dir} recorded no instant; nothing to film")
    _ensure_backend()
    params = build_params(spec)
    plant = build_plant(spec, params)
    t = np.asarray(res.t, dtype=float)
    replay = OpenLoopReplay(t, res.u[:, 0], res.u[:, 1], interpolation="zoh", source=f"the inputs of {run_dir}")
    t_span = float(t[-1] - t[0])
    frame_fps = fps
    slow = ""
    if expected_frames(t_span, fps) < MIN_FRAMES:
        frame_fps = min(1.0 / spec.control_dt, MIN_FRAMES / max(t_span, spec.control_dt))
        every = "every control interval is a frame" if frame_fps * spec.control_dt > 0.999 else \
            f"{frame_fps:.4g} frames per simulated second"
        slow = f"; the run lasted {t_span + spec.control_dt:.3g} s, so {every} (slow motion)"
    kwargs = {"t_end": t_span if n > 1 else spec.control_dt, "x0": np.asarray(res.x[0], dtype=float),
              "t0": float(t[0]), "torque_limits": None, "alpha_margin": spec.alpha_margin, "hold": "zoh"}
    if n == 1:
        kwargs["t_end"] = spec.control_dt
    label = _label(spec, params.name)
    info = _film(plant, replay, None, kwargs, out, fps=fps, frame_fps=frame_fps, width=width, height=height,
                 camera=camera, progress=progress, label=label, name=spec.id, t_end=kwargs["t_end"],
                 overlay_reference=_RecordedReference(t, res.ref))
    m = min(len(info.result.t), n)
    dev = float(np.max(np.abs(info.result.x[:m] - res.x[:m]))) if m else float("nan")
    status = "" if res.ok else f"; the run itself failed at t = {res.failure_time:.4g} s ({res.failure_cause})"
    how = (f"replayed the {n} recorded inputs on MuJoCo rebuilt from the manifest (the folder does not record "
           f"MuJoCo's full state); largest difference from the recorded states {dev:.2g}{status}{slow}")
    return info, how


def check_video_size(fps, width, height) -> None:
    for nm, v in (("width", width), ("height", height)):
        if not isinstance(v, int) or isinstance(v, bool) or v < 32 or v % 2 or v > MAX_VIDEO_SIZE:
            raise ConfigError(f"video {nm} must be an even integer of 32 to {MAX_VIDEO_SIZE} pixels (the offscreen "
                              f"renderer's framebuffer), got {v!r}")
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 0 < fps <= 240):
        raise ConfigError(f"video fps must be a number in (0, 240], got {fps!r}")


def render_scenario(name_or_file: str, out: str | Path | None, *, run: int | str | None = None, quick: bool = False,
                    **options) -> VideoInfo:
    """Film run ``run`` (index or id; default the scenario's ``outputs.video_run``) of a scenario."""
    from pipesim.study.scenarios import load_scenario

    sc = load_scenario(name_or_file, quick=quick)
    if run is None:
        run = sc.video_run
    elif isinstance(run, int):
        if not 0 <= run < len(sc.runs):
            raise ConfigError(f"--run must be an index 0..{len(sc.runs) - 1} of scenario {sc.name!r}, got {run}")
        run = sc.runs[run].id
    vspec = sc.validation_of(run)
    if vspec is None:
        if run not in {r.id for r in sc.runs}:
            steps = [rid for v in sc.validation for rid in v.result_ids]
            raise ConfigError(f"scenario {sc.name!r} has no run {run!r}; runs: {', '.join(r.id for r in sc.runs)}"
                              + (f"; validation results: {', '.join(steps)}" if steps else ""))
        return render_run(sc.run(run), out, **options)
    return _render_step_result(sc, vspec, run, out, **options)


def _render_step_result(sc, vspec, result_id: str, out, *, t_end: float | None = None, **options) -> VideoInfo:
    """Run validation step ``vspec`` of scenario ``sc`` (``t_end``: its horizon instead of the
    step's) and film its result ``result_id`` as a saved run (:func:`render_saved`)."""
    import dataclasses
    import tempfile

    from pipesim.study.steps import run_step

    check_packages()
    check_video_size(options.get("fps", 30.0), options.get("width", 640), options.get("height", 480))
    if t_end is not None:
        vspec = dataclasses.replace(vspec, t_end=float(t_end))
    res = run_step(vspec, sc)[result_id]
    with tempfile.TemporaryDirectory(prefix="pipesim-video-") as tmp:
        res.save(Path(tmp) / result_id)
        info, _how = render_saved(Path(tmp) / result_id, out, **options)
    return dataclasses.replace(info, result=res)     # the step's own result (its reference, its errors)
