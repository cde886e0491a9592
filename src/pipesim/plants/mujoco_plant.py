"""The MuJoCo plant: the robot of :mod:`pipesim.multibody.mjcf` stepped through MuJoCo's step API.

One :meth:`MujocoPlant.step` holds ``u = (T_m, T_s)`` for ``control_dt`` and runs
``n = control_dt / timestep`` physics steps (refused unless ``n`` is a whole number). Before the
substeps the plant

* sets Eq. 13's axle friction ``Gamma b mu F_N |sin(alpha)|`` as the rotor hinge's
  ``dof_frictionloss`` (MuJoCo's native dry friction, opposing the rotor's motion; ``K_f`` is the
  hinge's damping, written by the builder);
* applies the loads through :class:`~pipesim.multibody.applied_loads.LoadApplier` (axial force on the stator,
  generalized forces on the rotor and steering input);
* keeps the six tangent wall planes (mocap bodies) on their wheels before every physics step.

``wall_update`` chooses how the planes follow the wheels:

* ``"native"``: a C ``mjcb_control`` callback (:mod:`pipesim.multibody.native_walls`) moves them inside
  ``mj_step``, so the substeps run as one ``mj_step(m, d, n)`` call (an ``mj_forward`` between
  steps, which runs the callback too, is detected by its call counter and undone);
* ``"step"``: Python, vectorised numpy after ``mj_kinematics``, before each ``mj_step``;
* ``"auto"`` (default): ``"native"`` where a C compiler is available, else ``"step"``;
* ``"interval"``: Python, once per control interval at each wheel's azimuth predicted for the
  middle of the interval's collision instants. Kept for measurement only: on Table 1 its
  leftover plane tilt disturbs the tiny steering inertia (alpha RMS error 117 % in the dynamics
  scenario, against 0.01 % per step).

In a pipe with friction zones each plane's sliding friction (``geom_friction``; the planes have
contact priority over the wheels) is set, wherever the plane is placed, from the zone under its
anchor point (:func:`pipesim.pipe.zone_friction`): by the Python update after placing it, by the
native callback for the next step's collision; the channel ``wall_friction_<wheel>`` records it.

``wall_normal="leg"`` (default) makes each plane normal to its leg axis (the contact stays on the
steering axis, as the corrected model assumes); ``"pipe"`` uses the exact tangent plane of the
cylinder at the wheel centre (Python updates only). ``load_update`` (default ``"interval"``)
computes the loads once per control interval or before every physics step; the two agree to
1e-7 in the drag test. The README of ``models/pipesim_robot`` gives the measured differences.

Timestep: 5e-4 s by default, the largest for which the contact ``solref`` time constant of
1 ms keeps MuJoCo's rule ``timeconst >= 2 x timestep``; halving it changes ``phi`` and ``z`` at
the end of the 2 s dynamics scenario by 0.11-0.18 %.

State. ``x = (phi, phi_dot, alpha, alpha_dot)`` is what the named sensors ``phi``, ``phi_dot``,
``alpha``, ``alpha_dot`` measure (jointpos/jointvel of ``rotor_hinge`` and
``steer_input_hinge``); it is read from the same ``qpos``/``qvel`` entries at the end of the
interval, because after ``mj_step`` MuJoCo's ``sensordata`` still describes the state one
physics step earlier. ``z``, ``z_dot`` are the stator origin's axial position and velocity.

Failure detection (after every control interval; each raises
:class:`~pipesim.errors.SimulationFailure` with ``time`` and ``cause``):

* ``"diverged"``: any MuJoCo warning raised during the interval (``data.warning``: a non-finite or
  huge ``qpos``, ``qvel`` or ``qacc``, which MuJoCo checks at every physics step, constraint
  buffer full, ...), at the time of the physics step that raised it (MuJoCo resets the data on a
  bad state and steps on from time 0; the plant counts back);
* ``"lost_wall"``: a wheel's normal force below ``lost_wall_fraction * F_N`` (default 5 %);
* ``"slip"``: the axial screw slip ``|z_dot - R tan(alpha) phi_dot|`` above
  ``slip_abs + slip_rel * |R tan(alpha) phi_dot|`` (default 5 mm/s + 10 %) for longer than
  ``slip_time`` (default 20 ms; a short excess during a torque step is soft-contact creep), or
  above ten times that limit at once; a wheel that loses the wall while the slip is beyond its
  limit is reported as the slip. With tyres (``tyre_law = "creep"``, :mod:`pipesim.tyres`) only
  while a wheel's tread is also at Coulomb's bound: below it the residual is creep and the
  tread's elastic motion;
* ``"unstable"``: a wheel lost the wall (or the robot slipped) after the whirl of steady screw
  motion (``docs/stability.md``) had grown: the stator's transverse amplitude (offset and tilt
  times the ring spacing, sampled every 5 ms) beyond ``whirl_amplitude`` while the rotor turns
  and growing; the message gives the growth rate fitted to the samples. The run still stops at
  the lost wall or slip, not at the onset.
"""

from __future__ import annotations

import bisect
import cmath
import dataclasses
import math
from typing import Sequence

import mujoco
import numpy as np

from pipesim.checks import check_bool, check_instance, check_number, check_vector
from pipesim.loads.laws import Load, check_loads
from pipesim.multibody.applied_loads import LoadApplier
from pipesim.dynamics.corrected import CorrectedModel
from pipesim.errors import ConfigError, RunStopped, SimulationFailure
from pipesim.dynamics.actuators import MotorLimits
from pipesim.multibody.mjcf import (
    DEFAULT_TIMESTEP, ContactSettings, ModelIndex, build_model, leg_slide_offset, model_pipe_radius,
    model_radius_profile, rolling_qvel, wall_poses,
)
from pipesim.params import RobotParams
from pipesim.tyres import tyre_of
from pipesim.pipe import Pipe, zone_friction_scalar
from pipesim.plants.base import Plant
from pipesim.plants.mujoco_channels import MujocoChannelRecorder, current_channels
from pipesim.plants.mujoco_events import ONLINE_KINDS, STUCK_SPEED, STUCK_TIME, TRAVEL_TOLERANCE

__all__ = ["MujocoPlant"]

#: MuJoCo's own warning texts (mju_warning), newest last, at most _MAX_WARNINGS: collected here
#: and written into each run's manifest (``plant.mujoco_warnings``) instead of MuJoCo's default of
#: printing them and appending to MUJOCO_LOG.TXT in the current folder.
_WARNINGS: list[str] = []
_MAX_WARNINGS = 1000


def _collect_warning(msg) -> None:
    text = msg.decode(errors="replace") if isinstance(msg, bytes) else str(msg)
    if len(_WARNINGS) >= _MAX_WARNINGS:
        del _WARNINGS[: len(_WARNINGS) - _MAX_WARNINGS + 1]
    _WARNINGS.append(" ".join(text.split()))


mujoco.set_mju_user_warning(_collect_warning)

_WALL_UPDATES = ("auto", "native", "step", "interval")

_LOAD_UPDATES = ("interval", "step")
_SQRT_HALF = math.sqrt(0.5)
_QPERM = np.array([1, 0, 3, 2])            # q * (0, 1, 0, 0) = (-x, w, z, -y)
_QSIGN = np.array([-1.0, 1.0, 1.0, -1.0])


def _profile_radius(zs, rs, z: float) -> float:
    """The piecewise-linear radius profile ``(zs, rs)`` (lists [m], ``zs`` increasing) at ``z`` [m],
    constant beyond its ends (scalar, for the per-interval updates)."""
    if z <= zs[0]:
        return rs[0]
    if z >= zs[-1]:
        return rs[-1]
    i = bisect.bisect_right(zs, z) - 1
    return rs[i] + (rs[i + 1] - rs[i]) * (z - zs[i]) / (zs[i + 1] - zs[i])


#: Least settle [s] of a plant on tyres (MujocoPlant.reset): the treads' quasi-static relaxation.
TYRE_SETTLE_TIME = 0.25


class MujocoPlant(Plant):
    """MuJoCo plant of the robot in its pipe.

    Parameters
    ----------
    params : RobotParams
        Parameter set; the MuJoCo model is built from it (:func:`pipesim.multibody.mjcf.build_spec`).
    pipe : Pipe or any spelling of :meth:`pipesim.pipe.Pipe.parse`
        The pipe (default ``"vertical"``): a straight pipe of one radius ``rho`` (default
        ``R = b + r``). At ``rho != R`` the legs sit compressed by ``R - rho`` and their springs
        press with ``F_N + k (R - rho)``; Eq. 13's friction and the lost-wall threshold use that
        force and the kinematics ``rho`` (:meth:`~pipesim.pipe.Pipe.seated_params`).
    loads : sequence of Load
        External loads (drag, disturbances), applied by a :class:`~pipesim.multibody.applied_loads.LoadApplier`.
    control_dt : float
        Length of one :meth:`step` [s]; must be a whole number of physics steps.
    timestep : float, optional
        Physics timestep [s]; default :data:`~pipesim.multibody.mjcf.DEFAULT_TIMESTEP` (5e-4 s).
    gravity : bool
        False switches gravity off.
    wall_update : "auto", "native", "step" or "interval"
        How the wall planes follow the wheels (see module docstring).
    wall_normal : "leg" or "pipe"
        Plane normal along the leg axis or the exact cylinder normal (see module docstring).
    load_update : "interval" or "step"
        When the loads are recomputed.
    contact : ContactSettings, optional
        Contact and equality-constraint softness.
    impratio : float, optional
        Overrides ``contact.impratio`` (default 100). MuJoCo's friction creeps like a viscous
        law whose coefficient grows in proportion to ``impratio``: a robot held by its holding
        torque slides down 0.12-3.1 mm/s (``alpha`` 0-1.2) at 100, 0.001-0.037 mm/s at 1e4
        (``docs/holding.md``); the stability study's numbers are for 100.
    actuator_limits : (T_m_max, T_s_max), optional
        Symmetric motor limits [N m]; default none.
    check_failures : bool
        Set False to run on regardless (diagnostics).
    lost_wall_fraction, slip_abs, slip_rel, slip_time, whirl_amplitude
        Failure thresholds (module docstring); ``whirl_amplitude`` [m] defaults to 4 % of the
        legs' preload compression ``F_N / k``.
    settle_time : float
        Duration of the leg settling in :meth:`reset` [s] (on tyres at least
        :data:`TYRE_SETTLE_TIME`, gravity on and the rotor held: the treads take the load).
    whirl_seed : float, optional
        The stator's offset [m] from the pipe axis (along world x, no tilt) that :meth:`reset`
        starts every run from, after the settle: the seed an unstable whirl grows from, which sets
        when it reaches ``whirl_amplitude`` (about ``ln(whirl_amplitude / seed) / growth`` s). 0
        puts the stator on the axis exactly. Default None: where the settle leaves it, the contact
        solver's residue (Table 3, vertical: 15-47 nm and 0.2 urad of tilt at every alpha but the
        model's home pose 0.3, where it is 1e-13 m). Only in a pipe without transverse gravity
        (vertical, or gravity off): a sagging stator's offset is its sag.
    axle_friction_law : "dry" or "regularized"
        ``"dry"`` (default): Eq. 13 as MuJoCo's stiff dry friction (the rotor sticks; creep
        0.004 rad/s under half the friction torque). ``"regularized"``: the same
        ``dof_frictionloss`` with its constraint softness set every control interval so that the
        creep slope equals the corrected model's ``T_f / omega_f`` (its ``tanh(phi_dot /
        omega_f)`` law): from MuJoCo's soft-constraint creep ``v = T (1 - d) tc / (2 I)``,
        ``d = 1 - 2 I omega_f / (T_f tc)`` with ``I = 1 / (M^-1)_rotor``. For like-for-like
        comparisons with the analytic plant near zero rotor speed.
    stop_on : sequence of str
        Event kinds (``deposit_contact``, ``bead_contact``, ``leg_travel``, ``stuck``) that end the
        run where one first happens, checked after every control interval: :class:`~pipesim.errors.RunStopped`,
        which :func:`~pipesim.simulate.simulate` turns into an ok, shorter run with ``stopped_on``
        in the manifest. Every run's manifest lists its ``events``
        (:mod:`pipesim.plants.mujoco_events`).
    stuck_speed, stuck_time : float
        The ``stuck`` event [m/s, s] (defaults 1 mm/s, 0.5 s): ``|z_dot|`` below ``stuck_speed``
        for ``stuck_time`` while ``|T_m|`` is at its limit (within 1 %). The limit is the smaller
        of ``actuator_limits[0]`` and the run's ``torque_limits[0]``
        (:func:`~pipesim.simulate.simulate` passes it, :meth:`set_torque_limits`); without either
        ``stuck`` cannot happen, and ``stop_on=["stuck"]`` is refused when the run starts.
    wall_tilt : bool
        In a radius profile, tilt each wall plane by the local cone angle ``atan(d rho / dz)``
        (default) or keep it normal to the leg at the local radius. The tilt is the true wall,
        and it moves a sphere wheel's contact ``r sin(beta)`` off the steering axis: the
        circumferential friction then steers the wheels (Table 3 with SMC loses a wheel within
        30 ms of entering a 0.04 reducer cone); False keeps the contact on the steering axis,
        as the corrected model assumes, and the legs still follow ``rho(z)``.
    """

    name = "mujoco"

    def __init__(
        self,
        params: RobotParams,
        *,
        pipe: Pipe | str | float = "vertical",
        loads: Sequence[Load] = (),
        control_dt: float = 0.001,
        timestep: float | None = None,
        gravity: bool = True,
        wall_update: str = "auto",
        wall_normal: str = "leg",
        load_update: str = "interval",
        contact: ContactSettings | None = None,
        impratio: float | None = None,
        actuator_limits: tuple[float, float] | None = None,
        check_failures: bool = True,
        lost_wall_fraction: float = 0.05,
        slip_abs: float = 0.005,
        slip_rel: float = 0.10,
        slip_time: float = 0.02,
        whirl_amplitude: float | None = None,
        settle_time: float = 0.03,
        whirl_seed: float | None = None,
        axle_friction_law: str = "dry",
        wall_tilt: bool = True,
        stop_on: Sequence[str] | str = (),
        stuck_speed: float = STUCK_SPEED,
        stuck_time: float = STUCK_TIME,
    ):
        check_instance(params, "MujocoPlant(params=...)", RobotParams, "a RobotParams (e.g. load_params('table3'))")
        timestep = check_number(DEFAULT_TIMESTEP if timestep is None else timestep, "MujocoPlant(timestep=...)",
                                positive=True)
        control_dt = check_number(control_dt, "MujocoPlant(control_dt=...)", positive=True)
        gravity = check_bool(gravity, "MujocoPlant(gravity=...)")
        loads = check_loads(loads, "MujocoPlant(loads=...)")
        actuator_limits = check_vector(actuator_limits, "MujocoPlant(actuator_limits=...)", 2, allow_none=True,
                                       positive=True)
        ratio = control_dt / timestep
        nstep = int(round(ratio))
        if nstep < 1 or abs(ratio - nstep) > 1e-9 * max(1.0, ratio):
            raise ConfigError(
                f"control_dt = {control_dt} s is not a whole number of physics steps of "
                f"timestep = {timestep} s (ratio {ratio:.6g})"
            )
        if nstep > 100_000:     # as the analytic plant's substeps: a mistyped timestep, not a setting
            raise ConfigError(f"MujocoPlant(timestep=...) gives {nstep} physics steps per control interval of "
                              f"{control_dt:g} s, more than 100000; got timestep = {timestep:g} s")
        for key, val, allowed in (("wall_update", wall_update, _WALL_UPDATES),
                                  ("load_update", load_update, _LOAD_UPDATES)):
            if val not in allowed:
                raise ConfigError(f"{key} must be one of {', '.join(allowed)}, got {val!r}")
        pipe = Pipe.parse(pipe)
        self.params = params
        self.pipe = pipe
        self.control_dt = control_dt
        self.timestep = timestep
        self.nstep = nstep
        self.gravity = bool(gravity)
        if wall_normal not in ("pipe", "leg"):
            raise ConfigError(f"wall_normal must be 'pipe' or 'leg', got {wall_normal!r}")
        self.wall_normal = wall_normal
        if wall_update in ("auto", "native"):
            from pipesim.multibody import native_walls

            ok, why = native_walls.available() if wall_normal == "leg" else (False, "wall_normal='pipe'")
            if wall_update == "native" and not ok:
                raise ConfigError(f"wall_update='native' is unavailable: {why}")
            wall_update = "native" if ok else "step"
            self.native_unavailable_reason = "" if ok else why
        if params.tyre_law == "creep":
            from pipesim.multibody import native_walls

            ok, why = native_walls.available()
            if not ok:
                raise ConfigError(f"tyre_law 'creep' of parameter set {params.name!r} needs the native callback "
                                  f"(pipesim.multibody.native_walls), which is unavailable: {why}")
        self.tyre = tyre_of(params)
        self.wall_update = wall_update
        self.load_update = load_update
        self._native_interval = wall_update == "native" and load_update == "interval"
        self.contact = contact or ContactSettings()
        if impratio is not None:
            self.contact = dataclasses.replace(
                self.contact, impratio=check_number(impratio, "MujocoPlant(impratio=...)", positive=True))
        self.check_failures = bool(check_failures)
        self.lost_wall_fraction = check_number(lost_wall_fraction, "MujocoPlant(lost_wall_fraction=...)",
                                               positive=True, high=1.0)   # of F_N: above 1 every wheel is "lost"
        self.slip_abs = float(slip_abs)
        self.slip_rel = float(slip_rel)
        self.slip_time = float(slip_time)
        # 4 % of the legs' preload compression F_N / k (0.2 mm on Table 3): measured, a wheel of the
        # growing whirl unloads at an amplitude of 0.4-0.9 mm (Table 3, 20-40 rad/s), and the sag in a
        # horizontal pipe is 0.08 mm
        self.whirl_amplitude = check_number(
            0.04 * params.normal_force / params.spring_stiffness if whirl_amplitude is None else whirl_amplitude,
            "MujocoPlant(whirl_amplitude=...)", positive=True)
        # simulated at every reset: more than a second of settling is a mistyped value, not a setting
        self.settle_time = check_number(settle_time, "MujocoPlant(settle_time=...)", positive=True, high=1.0)
        self.whirl_seed = None if whirl_seed is None else check_number(whirl_seed, "MujocoPlant(whirl_seed=...)")
        if axle_friction_law not in ("dry", "regularized"):
            raise ConfigError(f"axle_friction_law must be 'dry' or 'regularized', got {axle_friction_law!r}")
        self.axle_friction_law = axle_friction_law
        self.wall_tilt = check_bool(wall_tilt, "MujocoPlant(wall_tilt=...)")


        if not isinstance(stop_on, (str, list, tuple)) or not all(isinstance(k, str) for k in stop_on):
            raise ConfigError(f"MujocoPlant(stop_on=...) must list event kinds among {', '.join(ONLINE_KINDS)}, "
                              f"got {stop_on!r} ({type(stop_on).__name__})")
        stop_on = [k.strip() for k in stop_on.split(",") if k.strip()] if isinstance(stop_on, str) else list(stop_on)
        for kind in stop_on:
            if kind not in ONLINE_KINDS:
                raise ConfigError(f"MujocoPlant(stop_on=...) must list event kinds among {', '.join(ONLINE_KINDS)}, "
                                  f"got {kind!r}")
        if ("deposit_contact" in stop_on and not pipe.deposits) or ("bead_contact" in stop_on and not pipe.weld_beads):
            raise ConfigError(f"MujocoPlant(stop_on={stop_on!r}): the pipe has no "
                              f"{'deposits' if 'deposit_contact' in stop_on and not pipe.deposits else 'weld beads'}")
        self.stop_on = tuple(stop_on)
        self.stuck_speed = check_number(stuck_speed, "MujocoPlant(stuck_speed=...)", positive=True)
        self.stuck_time = check_number(stuck_time, "MujocoPlant(stuck_time=...)", positive=True)
        self._run_tm_limit = None         # the run's torque_limits[0] (set_torque_limits)
        self._regularized = axle_friction_law == "regularized"

        self.model = build_model(params, pipe=pipe, gravity=gravity, timestep=timestep,
                                 contact=self.contact, actuator_limits=actuator_limits)
        # a vertical pipe's gravity has cos(pi/2) g = 6e-16 m/s^2 across: no transverse load
        if self.whirl_seed is not None and math.hypot(*self.model.opt.gravity[:2]) > 1e-12 * 9.81:
            raise ConfigError(f"MujocoPlant(whirl_seed={self.whirl_seed!r}) needs a pipe without transverse gravity "
                              f"(vertical, or gravity=False); got pipe {pipe.name!r} with gravity: the stator's offset "
                              "there is its sag")
        self.data = mujoco.MjData(self.model)
        self.idx = ModelIndex.from_model(self.model)
        # the analytic companion (loads, Eq. 13) sees the uniform pipe of the rotor ring's starting radius;
        # in a radius profile the plant updates R and Eq. 13's F_N every interval (_follow_profile)
        self.analytic = CorrectedModel(params, pipe=pipe.at(params, params.ring_spacing), gravity=gravity)
        self.seated = self.analytic.params   # the robot seated in the pipe (R -> rho, F_N + k (R - rho))
        self.plugin = LoadApplier(loads, self.analytic, stator_body=self.idx.stator_body,
                                 rotor_dof=self.idx.rotor_dof, input_dof=self.idx.input_dof)
        self._has_loads = self.plugin.active
        m = self.model
        self._R = model_pipe_radius(m)
        self._leg_q0 = np.array([leg_slide_offset(m, params, ring="rotor")] * 3
                                + [leg_slide_offset(m, params, ring="stator")] * 3)
        prof_z, prof_r = model_radius_profile(m)
        # radius profile (z, rho, segment slopes) or None in a uniform pipe
        self._profile = ((prof_z, prof_r, np.diff(prof_r) / np.diff(prof_z), prof_z.tolist(), prof_r.tolist())
                         if prof_z.size >= 2 else None)
        if self._profile is not None and not self.wall_tilt:
            self._profile = (prof_z, prof_r, np.zeros(prof_z.size - 1)) + self._profile[3:]
        self._ring_spacing = float(params.ring_spacing)
        self._tf_max = self.seated.axle_friction_torque_max
        self._lost_wall_force = self.lost_wall_fraction * self.seated.normal_force   # [N]
        self._key_home = int(m.key("home").id)
        self._stale = True        # data.xpos etc. older than qpos (true after mj_step)
        self._slip_since = None
        self._failed: SimulationFailure | None = None
        # whirl samples every 5 ms (2.5 us each, 0.5 us per 1 ms interval; the fastest whirl of the
        # envelope, 40 1/s at 40 rad/s and alpha 0.8, takes 5 samples to e-fold)
        self._whirl_every = max(1, int(round(0.005 / control_dt)))
        self._reset_warnings = (int(mujoco.mjtWarning.mjWARN_BADQPOS), int(mujoco.mjtWarning.mjWARN_BADQVEL),
                                int(mujoco.mjtWarning.mjWARN_BADQACC))
        self._act_limited = bool(m.actuator_forcelimited.any())
        # the parameters' motor band (pipesim.dynamics.actuators), applied to every input and counted
        self._motor = MotorLimits(params) if params.has_motor_limits else None
        self.saturated = [0, 0]
        self._act_tm = float(m.actuator_forcerange[0, 1]) if m.actuator_forcelimited[0] else math.inf
        self._gear0 = float(m.actuator_gear[0, 0])
        self._stuck_watch = "stuck" in self.stop_on
        self._stuck_since, self._stuck_row = None, (0.0, 0.0, 0.0)
        self._cache_views()
        # friction zones: each plane's sliding friction from the zone under its anchor point
        self._zones = [zn.as_row() for zn in pipe.friction_zones]
        # a contact patch's torsional coefficient (2/3) mu a follows the zone's mu too
        self._scrub_per_mu = 2.0 / 3.0 * params.contact_patch_radius
        self._wall_geoms = np.array([m.geom(f"wall_{kind}_{k}_plane").id for kind in ("rotor", "stator")
                                     for k in range(3)], dtype=np.intp)
        self._wall_geom_list = self._wall_geoms.tolist()
        self._geom_friction_mv = memoryview(m.geom_friction.reshape(-1))
        self._configure_native()
        self._calibrate_springs()
        self.reset(np.zeros(4))
        self.scrub_damping, self.scrub_velocity = self._scrub_law()
        if self.scrub_damping > 0:   # the companion's scrub law is the plant's own (steering holds use it)
            self.analytic = CorrectedModel(params, pipe=pipe.at(params, params.ring_spacing), gravity=gravity,
                                           scrub_velocity=self.scrub_velocity)

    def _cache_views(self) -> None:
        """Persistent numpy views into MjData and work buffers (each attribute access costs ~0.1-7 us)."""
        d, ix = self.data, self.idx
        self._qpos, self._qvel, self._xpos, self._sd = d.qpos, d.qvel, d.xpos, d.sensordata
        self._rotor_dof, self._wz_dof = ix.rotor_dof, ix.stator_dof + 5
        # addresses of x = (phi, phi_dot, alpha, alpha_dot), z and z_dot; scalars are read and
        # written through memoryviews (Python floats, ~20 ns an access against ~45 ns for numpy)
        self._adr_x = (int(ix.rotor_qpos), int(ix.rotor_dof), int(ix.input_qpos), int(ix.input_dof))
        self._adr_z, self._adr_zd = int(ix.stator_qpos) + 2, int(ix.stator_dof) + 2
        self._adr_stator_q = int(ix.stator_qpos)
        self._q_mv, self._v_mv = memoryview(d.qpos), memoryview(d.qvel)
        self._ctrl = d.ctrl
        self._ctrl_mv = memoryview(d.ctrl)
        self._frictionloss = memoryview(self.model.dof_frictionloss)
        self._warn = memoryview(d.warning.number)   # live view of MuJoCo's warning counters
        self._wheel_bodies = np.ascontiguousarray(ix.wheel_bodies, dtype=np.intp)
        self._xmat = d.xmat
        self._leg_bodies = np.array([self.model.body(f"{kind}_leg_{k}").id for kind in ("rotor", "stator")
                                     for k in range(3)], dtype=np.intp)
        self._mbuf = np.zeros((6, 9))
        self._unit = np.zeros((1, self.model.nv))
        self._minv_col = np.zeros((1, self.model.nv))
        self._qbuf = np.zeros((6, 4))
        self._mquat = d.mocap_quat
        self._mpos = d.mocap_pos
        self._xquat = d.xquat
        self._is_rotor = np.array([True] * 3 + [False] * 3)
        self._stale = True
        self._cbuf = np.zeros((6, 3))
        # complex views: (x + i y) of each row
        self._cxy = np.ndarray((6,), dtype=np.complex128, buffer=self._cbuf, strides=(24,))
        if not np.array_equal(ix.mocap_ids, np.arange(6)) or self.model.nmocap != 6:
            raise ConfigError(f"expected the six wall planes as mocap bodies 0..5, got {ix.mocap_ids}")
        self._mpos_xy = np.ndarray((6,), dtype=np.complex128, buffer=d.mocap_pos, strides=(24,))
        self._mquat_wx = np.ndarray((6,), dtype=np.complex128, buffer=d.mocap_quat, strides=(32,))
        self._mquat_yz = np.ndarray((6,), dtype=np.complex128, buffer=d.mocap_quat, offset=16, strides=(32,))
        self._rot = np.ones(6, dtype=np.complex128)
        a0 = int(ix.sensor_contact[0])
        if not np.array_equal(ix.sensor_contact, a0 + 7 * np.arange(6)):
            raise ConfigError(f"contact sensors must be contiguous blocks of 7, got addresses {ix.sensor_contact}")
        self._fn = self._sd[a0 + 1: a0 + 1 + 42: 7]       # normal force of each wheel (view)
        self._fn_obs = None                                 # ... on deposits and beads (view)
        if self.pipe.deposits or self.pipe.weld_beads:
            b0 = int(self.model.sensor("rotor_wheel_0_obstacle").adr[0])
            self._fn_obs = self._sd[b0 + 1: b0 + 1 + 42: 7]
            self._obs_adr = b0
        self._slide_qpos = np.concatenate([ix.rotor_slide_qpos, ix.stator_slide_qpos]).astype(np.intp)

    def _configure_native(self) -> None:
        """Write the native callback's configuration into ``data.userdata`` (enabled only in native mode)."""
        from pipesim.multibody.native_walls import (MAGIC, NUSERDATA, OFFSETS, TYRE, TYRE_HEADER, TYRE_ROW,
                                                    ZONE_HEADER, tyre_block_size, zone_block_size)
        from pipesim.multibody.tyre_bench import WALL_NAMES, WHEEL_NAMES, tyre_rows

        if self.model.nuserdata < NUSERDATA:
            raise ConfigError(f"model has nuserdata = {self.model.nuserdata}, the wall callback needs {NUSERDATA}")
        ud = np.zeros(self.model.nuserdata)
        pz, pr = model_radius_profile(self.model)
        if pz.size >= 2:
            n = pz.size
            ud[OFFSETS["profile_n"]] = n if self.wall_tilt else -n
            ud[OFFSETS["profile"]: OFFSETS["profile"] + n] = pz
            ud[OFFSETS["profile"] + n: OFFSETS["profile"] + 2 * n] = pr
        ud[OFFSETS["magic"]] = MAGIC
        ud[OFFSETS["radius"]] = self._R
        ud[OFFSETS["rotor_dof"]] = self.idx.rotor_dof
        ud[OFFSETS["wz_dof"]] = self.idx.stator_dof + 5
        ud[OFFSETS["enabled"]] = 1.0 if self.wall_update == "native" else 0.0
        ud[OFFSETS["legs"]: OFFSETS["legs"] + 6] = self._leg_bodies
        ud[OFFSETS["wheels"]: OFFSETS["wheels"] + 6] = self._wheel_bodies
        ud[OFFSETS["mocap"]: OFFSETS["mocap"] + 6] = self.idx.mocap_ids
        zb = NUSERDATA + 2 * (pz.size if pz.size >= 2 else 0)
        self._zone_mu_adr = None
        if self._zones:
            ud[zb], ud[zb + 1] = len(self._zones), self.params.wall_friction
            ud[zb + 2: zb + 8] = self._wall_geoms
            ud[zb + 8: zb + 14] = self.params.wall_friction
            ud[zb + 14] = self._scrub_per_mu
            rows = np.array(self._zones, dtype=float).ravel()
            ud[zb + ZONE_HEADER: zb + ZONE_HEADER + rows.size] = rows
            self._zone_mu_adr = zb + 8      # the six coefficients last written (recorded)
        self._tyre_adr = None
        if self.tyre is not None:
            self._tyre_adr = zb + zone_block_size(len(self._zones))
            ud[OFFSETS["tyres"]] = self._tyre_adr
            ud[self._tyre_adr: self._tyre_adr + tyre_block_size(6)] = tyre_rows(
                self.model, self.params, wheels=WHEEL_NAMES, walls=WALL_NAMES)
        self._ud_config = ud         # written into data.userdata by reset (mj_resetData clears it)
        # with tyres, the screw slip fails a run only while a wheel's tread is at Coulomb's bound:
        # below it the kinematic residual is creep and the tread's elastic motion, not slip
        self._tyre_sliding = None
        if self._tyre_adr is not None:
            first = self._tyre_adr + TYRE_HEADER + TYRE["sliding"]
            self._tyre_sliding = self.data.userdata[first: first + 6 * TYRE_ROW: TYRE_ROW]
        self._ud = memoryview(self.data.userdata)
        self._counter = OFFSETS["counter"]

    def _limit(self, u):
        """``u`` clipped to the motors' torque-speed band at the current state; intervals at its edge counted."""
        a0, a1, s0, s1 = self._motor.clip_scalar(self.state_tuple(), u)
        self.saturated[0] += s0
        self.saturated[1] += s1
        return a0, a1

    def _scrub_law(self) -> tuple[float, float]:
        """``(c, omega_s)`` of the contact patches' torsional friction on the steering (``(0, inf)``
        without patches): below its bound MuJoCo's soft torsional friction is the linear creep law
        ``T = c alpha_dot``, ``c = sum_k B_k / R_k`` over the rotor wheels' torsional constraint rows
        (reference-acceleration damping ``B`` over regularisation ``R``), measured at the rest state;
        ``omega_s = Gamma T_sc / c`` is the rate at which it reaches the bound (the corrected model's
        ``scrub_velocity``)."""
        p = self.seated
        if p.contact_patch_radius <= 0:
            return 0.0, math.inf
        m, d = self.model, self.data
        mujoco.mj_forward(m, d)
        rotor = {int(m.geom(f"rotor_wheel_{k}_collision").id) for k in range(3)}
        c = 0.0
        for i in range(d.ncon):
            con = d.contact[i]
            if con.dim >= 4 and (con.geom1 in rotor or con.geom2 in rotor):
                row = con.efc_address + 3
                c += float(d.efc_KBIP[row, 1] / d.efc_R[row])
        self.reset(np.zeros(4))     # leaves the data as a plain reset does (the native walls' counter)
        if not c > 0:
            raise ConfigError("no torsional friction rows at the rotor wheels' contacts (contact patch set)")
        return c, p.n_wheels * p.scrub_torque_max / c

    def _calibrate_springs(self) -> None:
        """Shift each leg's ``springref`` by its rest penetration so the rest normal force is ``F_N``.

        The soft contact lets a wheel sink a little into the wall (0.05-0.15 mm with the default
        contact settings), which moves the slide outwards and relaxes the spring by ``k q``; a
        settle at zero gravity measures the slide positions ``q`` and adds their departure from
        the keyframe's ``rho - R`` to ``springref`` (the compression by the pipe is kept).
        """
        m, d, ix = self.model, self.data, self.idx
        g = m.opt.gravity.copy()
        m.opt.gravity[:] = 0.0
        self.reset(np.zeros(4), _settle_only=True)
        m.opt.gravity[:] = g
        for adr, q0 in zip(np.concatenate([ix.rotor_slide_qpos, ix.stator_slide_qpos]), self._leg_q0):
            m.qpos_spring[adr] += d.qpos[adr] - q0

    # ------------------------------------------------------------------------------------------
    def reset(self, x0: np.ndarray, *, z0: float = 0.0, t0: float = 0.0, _settle_only: bool = False) -> None:
        """Put the robot at ``x0 = (phi, phi_dot, alpha, alpha_dot)``, axial position ``z0`` [m], time ``t0`` [s].

        The legs are first settled for ``settle_time`` at zero velocity with the axial component
        of gravity off (the transverse one on, so a horizontal pipe's sag is settled too) and the
        motors off; then ``phi``, ``alpha`` and ``z`` are restored exactly, velocities are set
        consistent with rolling (Eqs. 1-2: ``z_dot = R tan(alpha) phi_dot``, wheel spins
        ``-(R/r) phi_dot / cos(alpha)``, stator wheel spins ``z_dot / r_s``), gravity is restored
        and the clock is set to ``t0``.
        """
        if not _settle_only:
            self._warnings_from = len(_WARNINGS)     # the run's own MuJoCo warnings start here
            self.saturated = [0, 0]                  # control intervals with T_m, T_s at the motor band's edge
        x0 = np.ascontiguousarray(x0, dtype=np.float64)
        if x0.shape != (4,):
            raise ConfigError(f"x0 must have shape (4,), got {x0.shape}")
        if not np.isfinite(x0).all():
            raise ConfigError(f"x0 must be finite, got {x0}")
        if abs(x0[2]) >= 0.5 * math.pi - 1e-3:
            raise ConfigError(f"x0 alpha = {x0[2]} rad is at the singular pi/2 (Eq. 1)")
        m, d, ix = self.model, self.data, self.idx
        mujoco.mj_resetDataKeyframe(m, d, self._key_home)
        d.userdata[:] = self._ud_config
        phi, phid, alpha, alphad = (float(v) for v in x0)

        def pose():
            d.qpos[ix.stator_qpos + 2] = z0
            d.qpos[ix.rotor_qpos] = phi
            d.qpos[ix.steer_qpos] = alpha
            d.qpos[ix.input_qpos] = alpha

        pose()
        self.plugin.clear(d)
        d.ctrl[:] = 0.0
        # settle the legs: axial gravity off, zero velocity. On tyres the treads carry the load
        # elastically: they are settled under the whole gravity, the rotor held by the static
        # holding torque and the velocities zeroed every step (a quasi-static relaxation, e^-1 in
        # about 100 steps), so the run starts with the treads preloaded as a robot standing in the
        # pipe has them, not with its weight dropped onto unloaded springs (which overshoot them
        # past Coulomb's bound at high alpha)
        g = m.opt.gravity.copy()
        tyred = self.tyre is not None and not _settle_only
        if not tyred:
            m.opt.gravity[:] = (g[0], g[1], 0.0)
        self._set_friction(alpha)
        mujoco.mj_forward(m, d)
        self._stale = False
        nsettle = int(round(self.settle_time / self.timestep))
        if tyred:
            nsettle = max(nsettle, int(round(TYRE_SETTLE_TIME / self.timestep)))
            # a generalized force, whatever the rotor's actuator is (a held screw's is a servo)
            d.qfrc_applied[self._rotor_dof] += self._holding_torque(alpha)
        for _ in range(nsettle):
            self._place_walls(0.0)
            mujoco.mj_step(m, d)
            if tyred:   # the callback finishes the treads' update with the step's end velocity ...
                mujoco.mj_forward(m, d)
            self._stale = True
            d.qvel[:] = 0.0   # ... before the velocities go
        if tyred:
            d.qfrc_applied[self._rotor_dof] = 0.0
        m.opt.gravity[:] = g
        if _settle_only:
            return
        if self.whirl_seed is not None:   # on the axis (the symmetric equilibrium), then the seed
            a = ix.stator_qpos
            d.qpos[a:a + 2] = (self.whirl_seed, 0.0)
            quat = d.qpos[a + 3:a + 7]
            quat[1:3] = 0.0
            quat /= np.linalg.norm(quat)
        pose()
        d.qvel[:] = rolling_qvel(m, ix, self.params, phid, alpha, alphad)
        d.time = float(t0)
        for w in d.warning:
            w.number = 0
        mujoco.mj_forward(m, d)
        self._stale = False
        self._place_walls(0.0)   # exact for t0 (a native callback in mj_forward predicted t0 + dt)
        self._counter_end = self._ud[self._counter]   # the callback's count the next step starts from
        self._slip_since = None
        self._stuck_since = None
        lim = self.motor_limit
        self._tm_limit = math.inf if lim is None else lim     # no limit: never stuck
        self._whirl_since, self._whirl_info, self._whirl_samples = None, None, []
        self.whirl_growth = math.nan   # [1/s] fitted when a run ends as "unstable"
        self._whirl_countdown = self._whirl_every
        self._failed = None

    def _holding_torque(self, alpha: float) -> float:
        """``T_m`` [N m] that holds the robot still at ``alpha`` against gravity (the corrected
        model's ``h_phi`` at rest; Eq. 13's dry friction is static there)."""
        return float(self.analytic.terms_scalar(0.0, alpha, 0.0)[2])

    # ------------------------------------------------------------------------------------------
    def _set_friction(self, alpha: float) -> None:
        """Eq. 13 as the rotor hinge's dry friction [N m] (and its softness if ``regularized``)."""
        r = self._rotor_dof
        tf = self._tf_max * abs(math.sin(alpha))
        self._frictionloss[r] = tf
        if self._regularized and tf > 0.0:
            m = self.model
            self._unit[0, r] = 1.0
            mujoco.mj_solveM(m, self.data, self._minv_col, self._unit)
            self._unit[0, r] = 0.0
            minv = self._minv_col[0, r]
            if minv > 0.0:   # factorised (after the first mj_forward)
                d = 1.0 - 2.0 * self.analytic.friction_velocity / (minv * tf * m.dof_solref[r, 0])
                d = min(max(d, 0.5), 0.9999)
                m.dof_solimp[r, 0] = d
                m.dof_solimp[r, 1] = d

    def _place_walls(self, ahead: float) -> None:
        """Move the six wall planes to their wheels, predicted ``ahead`` seconds after ``data.time``.

        Kinematics are refreshed first (``mj_kinematics``: after ``mj_step`` MuJoCo's ``xpos``,
        ``xquat`` still describe the state at the start of the last step). Azimuths turn at
        ``phi_dot + omega_z(stator)`` (rotor wheels) and ``omega_z(stator)`` (stator wheels).
        Vectorised over the six planes.

        ``wall_normal="leg"`` (default): the plane is normal to the leg axis ``n`` (z axis of the
        leg frame, 3-D), through ``R n + z_wheel e_z``; its orientation is the leg frame turned by
        pi about its x axis, ``q_leg * (0, 1, 0, 0) = (-x, w, z, -y)`` (so its normal is ``-n``; the
        rotation about the normal is immaterial for a sphere on a plane with isotropic friction).
        ``wall_normal="pipe"``: the pipe's tangent plane at the wheel centre's azimuth, point
        ``R e_r``, quaternion ``sqrt(0.5) (h, -conj(h))`` with ``h = e^{i psi / 2}`` (see
        :func:`pipesim.multibody.mjcf.wall_poses`).
        """
        if self._stale:
            mujoco.mj_kinematics(self.model, self.data)
            self._stale = False
        if ahead != 0.0:
            wz = self._qvel[self._wz_dof]
            th_r = (wz + self._qvel[self._rotor_dof]) * ahead
            th_s = wz * ahead
        if self.wall_normal == "leg":
            q = self._xquat.take(self._leg_bodies, axis=0)     # the method: np.take adds two Python calls
            if ahead != 0.0:  # q_z(theta) * q, theta per wheel
                c, s = self._cbuf[:, 0], self._cbuf[:, 1]
                c[:3], c[3:] = math.cos(0.5 * th_r), math.cos(0.5 * th_s)
                s[:3], s[3:] = math.sin(0.5 * th_r), math.sin(0.5 * th_s)
                w, x, y, z = q.T
                q = np.stack([c * w - s * z, c * x - s * y, c * y + s * x, c * z + s * w], axis=1)
            np.multiply(q[:, _QPERM], _QSIGN, out=self._mquat)
            self._xmat.take(self._leg_bodies, axis=0, out=self._mbuf)
            n = self._mbuf[:, 2::3]
            if ahead != 0.0:
                c2 = np.cos(np.where(self._is_rotor, th_r, th_s))
                s2 = np.sin(np.where(self._is_rotor, th_r, th_s))
                nx = c2 * n[:, 0] - s2 * n[:, 1]
                n[:, 1] = s2 * n[:, 0] + c2 * n[:, 1]
                n[:, 0] = nx
            np.multiply(n, self._R, out=self._mpos)
            self._mpos[:, 2] += self._xpos[:, 2].take(self._wheel_bodies)
            if self._profile is not None:
                self._profile_walls()
        else:
            self._xpos.take(self._wheel_bodies, axis=0, out=self._cbuf)
            u = self._cxy / np.abs(self._cxy)
            if ahead != 0.0:
                self._rot[:3] = cmath.exp(1j * th_r)
                self._rot[3:] = cmath.exp(1j * th_s)
                u = u * self._rot
            np.multiply(u, self._R, out=self._mpos_xy)
            h = np.sqrt(u)
            np.multiply(h, _SQRT_HALF, out=self._mquat_wx)
            np.multiply(np.conjugate(h), -_SQRT_HALF, out=self._mquat_yz)
            if self.tyre is not None:
                self._align_planes_with_axles(u)
            if self._profile is not None:
                self._mpos[:, 2] = np.take(self._xpos[:, 2], self._wheel_bodies)
                self._profile_walls()
        if self._zones:
            self._zone_friction()

    def _align_planes_with_axles(self, u: np.ndarray) -> None:
        """On tyres the wall plane's frame is the tyre's (x along the axle: :func:`pipesim.multibody.mjcf.
        tyre_gears`): turn each pipe-normal plane (x the pipe axis, y ``e_psi``) about its normal to
        the leg's x axis projected on the wall, ``beta = atan2(x_leg . e_psi, x_leg . e_z)`` (``u``:
        the planes' ``e_r`` as complex numbers)."""
        self._xmat.take(self._leg_bodies, axis=0, out=self._mbuf)
        lx, ly, lz = self._mbuf[:, 0], self._mbuf[:, 3], self._mbuf[:, 6]     # the legs' x axes
        beta = np.arctan2(-u.imag * lx + u.real * ly, lz)
        c, sn = np.cos(0.5 * beta), np.sin(0.5 * beta)
        w, x, y, z = self._mquat.T.copy()
        self._mquat[:] = np.stack([w * c - z * sn, x * c + y * sn, y * c - x * sn, z * c + w * sn], axis=1)

    def _zone_friction(self) -> None:
        """Each wall plane's sliding friction from the friction zone under its anchor point (where
        the leg axis meets the wall: the wheel's contact), for the next collision; the native
        callback does the same (:mod:`pipesim.multibody.native_walls`)."""
        pos = self._mpos.tolist()
        zw = self._xpos[:, 2].take(self._wheel_bodies).tolist()
        gf, ud, adr, scrub = self._geom_friction_mv, self._ud, self._zone_mu_adr, self._scrub_per_mu
        rows, base, R = self._zones, self.params.wall_friction, self._R
        prof = self._profile
        for k in range(6):
            x, y, z = pos[k]
            # the local radius at the wheel, as the native callback takes it
            rho = R if prof is None else _profile_radius(prof[3], prof[4], zw[k])
            mu = zone_friction_scalar(rows, base, z, math.atan2(y, x), rho)
            g = self._wall_geom_list[k]
            gf[3 * g] = mu
            if scrub > 0:
                gf[3 * g + 1] = scrub * mu
            ud[adr + k] = mu

    def _profile_walls(self) -> None:
        """Put the planes placed at radius ``R`` at the local radius ``rho(z_wheel)`` of the profile
        and tilt them by the cone angle ``atan(d rho / dz)`` about ``a = e_z x n / |n_xy|`` (``n``
        the plane's radial direction), so the plane is the cone's tangent plane; the native
        callback does the same (:mod:`pipesim.multibody.native_walls`)."""
        zs, rs, seg = self._profile[:3]
        zw = np.take(self._xpos[:, 2], self._wheel_bodies)
        n = self._mpos.copy()
        n[:, 2] -= zw
        n /= self._R
        rho = np.interp(zw, zs, rs)
        i = np.clip(np.searchsorted(zs, zw, side="right") - 1, 0, seg.size - 1)
        slope = np.where((zw < zs[0]) | (zw >= zs[-1]), 0.0, seg[i])
        np.multiply(n, rho[:, None], out=self._mpos)
        self._mpos[:, 2] += zw
        hb = 0.5 * np.arctan(slope)
        sb = np.sin(hb) / np.hypot(n[:, 0], n[:, 1])
        cb, ax, ay = np.cos(hb), -n[:, 1] * sb, n[:, 0] * sb
        w0, x0, y0, z0 = self._mquat.T.copy()
        q = self._mquat
        q[:, 0] = cb * w0 - ax * x0 - ay * y0
        q[:, 1] = cb * x0 + ax * w0 + ay * z0
        q[:, 2] = cb * y0 + ay * w0 - ax * z0
        q[:, 3] = cb * z0 + ax * y0 - ay * x0

    def _follow_profile(self) -> None:
        """In a radius profile: the kinematic radius ``R`` (slip check) is the local radius at the
        rotor wheels, and Eq. 13's friction follows the spring's ``F_N + k (R_nominal - rho)`` there."""
        rho = _profile_radius(self._profile[3], self._profile[4], self._q_mv[self._adr_z] + self._ring_spacing)
        self._R = rho
        p = self.params
        dr = p.pipe_radius - rho   # the leg compression: b - dr and F_N + k dr in Eq. 13
        self._tf_max = p.n_wheels * (p.leg_length - dr) * p.axle_friction * (p.normal_force + p.spring_stiffness * dr)

    def _apply_loads(self) -> None:
        if self._has_loads:
            q, v, a = self._q_mv, self._v_mv, self._adr_x
            self.plugin.apply(self.data, self.data.time, (q[a[0]], v[a[1]], q[a[2]], v[a[3]]), v[self._adr_zd])

    # ------------------------------------------------------------------------------------------
    def step(self, u: np.ndarray) -> None:
        """Advance ``control_dt`` with ``u = (T_m, T_s)`` [N m] held (zero-order hold), then check
        the failures of the module docstring.

        The closed loop's hot path: in the default configuration (native wall callback, loads once
        per interval) the Python here, ~250 bytecodes with the checks, is most of what a control
        interval costs beyond its ~30 us of physics, and it runs with cold caches (the physics step
        evicts it), so it is written as scalar reads and writes through memoryviews and local
        names, the failure checks inline, scalar comparisons before any numpy call.
        """
        if self._failed is not None:
            raise self._failed
        if self._motor is not None:
            u = self._limit(u)
        d, q, v = self.data, self._q_mv, self._v_mv
        a_phi, a_phid, a_alpha, a_alphad = self._adr_x
        a_zd = self._adr_zd
        if self._stuck_watch:   # the row (t, z_dot, T_m) this interval starts from, as recorded
            self._stuck_row = (d.time, v[a_zd], u[0])
        ctrl = self._ctrl_mv
        ctrl[0] = u[0]
        ctrl[1] = u[1]
        if self._profile is not None:
            self._follow_profile()
        self._set_friction(q[a_alpha])
        t_start = d.time
        if self._native_interval:   # the default: one mj_step call, the callback moves the walls
            if self._has_loads:       # _apply_loads, inline
                self.plugin.apply(d, t_start, (q[a_phi], v[a_phid], q[a_alpha], v[a_alphad]), v[a_zd])
            ud, counter, nstep = self._ud, self._counter, self.nstep
            c0 = ud[counter]
            if c0 != self._counter_end:   # an mj_forward since the last step moved the planes a step ahead
                self._replace_walls()
                c0 = ud[counter]
            mujoco.mj_step(self.model, d, nstep)
            end = self._counter_end = ud[counter]
            if end - c0 != nstep:
                self._callback_missed(t_start)
        else:
            self._step_python_walls()
        self._stale = True
        if self.check_failures:
            if any(self._warn):
                self._fail_diverged(t_start)
            # No separate finiteness check of qpos, qvel: MuJoCo checks both at the start of every
            # physics step and qacc after its forward pass (NaN, or beyond 1e10), resets the data on
            # a bad value and counts a warning, so a step without a warning ends on a finite state
            # (the implicit update solves with M - h D, positive definite). The warnings decide.
            screw = self._R * math.tan(q[a_alpha]) * v[a_phid]
            slip = v[a_zd] - screw
            countdown = self._whirl_countdown = self._whirl_countdown - 1
            if countdown <= 0:
                self._sample_whirl()
            if abs(slip) > self.slip_abs + self.slip_rel * abs(screw) and (
                    self._tyre_sliding is None or self._tyre_sliding.any()):
                self._slipping(slip, screw)
            elif self._slip_since is not None:
                self._slip_since = None
            fn = self._fn if self._fn_obs is None else self._fn + self._fn_obs   # a wheel on a deposit is held
            # the float min first (cheap); numpy's min decides (it propagates a NaN)
            if min(fn.tolist()) < self._lost_wall_force and fn.min() < self._lost_wall_force:
                self._lost_wall(fn)
        if self.stop_on:
            self._check_stop()

    def _callback_missed(self, t_start: float) -> None:
        """The native callback's counter did not advance by ``nstep`` over the interval begun at
        ``t_start`` [s]: a divergence (MuJoCo reset the data), else the walls stood still."""
        if any(self._warn):  # MuJoCo reset the data (bad qpos/qvel/qacc): divergence
            self._fail_diverged(t_start)
        # the walls stood still over this interval: a failure at its start (the rows before are
        # valid and kept by simulate), not an error that would drop them
        self._failed = SimulationFailure(
            f"t = {t_start:.4f} s: the native wall callback did not run (mjcb_control was replaced?); "
            "rerun with wall_update='step'", time=float(t_start), cause="native wall callback not running")
        raise self._failed

    def _step_python_walls(self) -> None:
        """The physics of one interval with the walls moved from Python (``wall_update`` ``step``
        or ``interval``) or the loads updated every physics step (``load_update="step"``)."""
        m, d, dt = self.model, self.data, self.timestep
        if self.wall_update == "interval" and self.load_update == "interval":
            self._apply_loads()
            # collision instants are the n substep starts: centre of them is (n-1)/2 steps ahead
            self._place_walls(0.5 * (self.nstep - 1) * dt)
            mujoco.mj_step(m, d, self.nstep)
            return
        if self.wall_update == "native" and self._ud[self._counter] != self._counter_end:
            self._replace_walls()
        if self.load_update == "interval":
            self._apply_loads()
        if self.wall_update == "interval":
            self._place_walls(0.5 * (self.nstep - 1) * dt)
        for _ in range(self.nstep):
            if self.load_update == "step":
                self._apply_loads()
            if self.wall_update == "step":
                self._place_walls(0.0)
            elif self.wall_update == "native":
                pass  # the callback moved them at the end of the previous step
            mujoco.mj_step(m, d)
            self._stale = True
        self._counter_end = self._ud[self._counter]

    def _slipping(self, slip: float, screw: float) -> None:
        """The screw slip ``slip`` [m/s] (against the rolling speed ``screw``) is beyond its limit
        now: fail once it has been so for ``slip_time``, or at once beyond ten times the limit."""
        limit = self.slip_abs + self.slip_rel * abs(screw)
        t = self.data.time
        if self._slip_since is None:
            self._slip_since = t
        if t - self._slip_since >= self.slip_time - 1e-12 or abs(slip) > 10.0 * limit:
            self._fail_first_cause(
                f"screw slip: z_dot - R tan(alpha) phi_dot = {slip:.4g} m/s against "
                f"{screw:.4g} m/s (limit {limit:.3g} m/s) since t = {self._slip_since:.4f} s", "slip")

    def _lost_wall(self, fn: np.ndarray) -> None:
        """A wheel's normal force ``fn`` (6,) [N] is below the lost-wall threshold: fail."""
        k = int(np.argmin(fn))
        wheel = (f"rotor wheel {k}" if k < 3 else f"stator wheel {k - 3}")
        self._fail_first_cause(f"{wheel} lost the wall (normal force {fn[k]:.3g} N < {self._lost_wall_force:.3g} N)",
                               "lost_wall")

    def _check_stop(self) -> None:
        """Raise :class:`~pipesim.errors.RunStopped` at the first ``stop_on`` event (sensors of the
        last physics step)."""
        for kind in self.stop_on:
            if kind == "stuck":
                self._check_stuck()
                continue
            if kind == "leg_travel":
                q = self.data.qpos[self._slide_qpos]
                hit = np.nonzero(np.abs(q) >= self.params.leg_travel - TRAVEL_TOLERANCE)[0]
            else:
                ix = self._obstacle_index(deposit=kind == "deposit_contact")
                hit = np.nonzero(ix >= 0)[0]
            if hit.size:
                from pipesim.plants.mujoco_channels import WHEELS

                t = float(self.data.time)
                self._failed = RunStopped(f"t = {t:.4f} s: {kind} of wheel {WHEELS[int(hit[0])]} (stop_on)",
                                          time=t, kind=kind)
                raise self._failed

    def _check_stuck(self) -> None:
        """``stuck`` (:mod:`pipesim.plants.mujoco_events`) on the row this interval started from:
        raise :class:`~pipesim.errors.RunStopped` once the rows since the first stuck one span
        ``stuck_time`` (the same rows the event is found in after the run)."""
        t0, zd0, u0 = self._stuck_row
        lim = self._tm_limit
        if abs(zd0) < self.stuck_speed and min(abs(u0) * self._gear0, self._act_tm) >= 0.99 * lim:
            if self._stuck_since is None:
                self._stuck_since = t0
            if t0 - self._stuck_since >= self.stuck_time - 1e-12:
                t = float(self.data.time)
                self._failed = RunStopped(
                    f"t = {t:.4f} s: stuck since t = {self._stuck_since:.4f} s (|z_dot| < {self.stuck_speed:g} m/s "
                    f"for {self.stuck_time:g} s with |T_m| at its {lim:g} N m limit) (stop_on)", time=t, kind="stuck")
                raise self._failed
        else:
            self._stuck_since = None

    @property
    def motor_limit(self) -> float | None:
        """The rotor motor's torque limit [N m]: the smaller of ``actuator_limits[0]`` and the
        run's ``torque_limits[0]`` (:meth:`set_torque_limits`); None if neither is set."""
        lims = [v for v in (self._act_tm if math.isfinite(self._act_tm) else None, self._run_tm_limit)
                if v is not None]
        return min(lims) if lims else None

    def set_torque_limits(self, limits) -> None:
        """The run's ``torque_limits`` ``(T_m_max, T_s_max)`` [N m] or None (called by
        :func:`~pipesim.simulate.simulate` before each run): the ``stuck`` event's limit. A
        ``stop_on`` with ``stuck`` and no limit at all is refused."""
        self._run_tm_limit = None if limits is None else float(limits[0])
        if "stuck" in self.stop_on and self.motor_limit is None:
            raise ConfigError("MujocoPlant(stop_on=['stuck']) needs a T_m limit (actuator_limits or the run's "
                              "torque_limits): stuck means |T_m| at its limit; got neither")

    def _obstacle_index(self, *, deposit: bool) -> np.ndarray:
        """(6,) index of the deposit (or bead) each wheel touches now, -1 if none."""
        from pipesim.plants.mujoco_channels import identify_obstacles

        b0 = self._obs_adr
        blk = self._sd[b0: b0 + 42].reshape(6, 7)
        found = np.where(blk[:, 1] > 0, blk[:, 0], 0.0)
        if not found.any():
            return np.full(6, -1.0)
        dep, bead = identify_obstacles(self.pipe, self.params, blk[:, 4:7], found)
        return dep if deposit else bead

    def _replace_walls(self) -> None:
        """Put the planes back on the wheels of the current state after an ``mj_forward`` outside
        :meth:`step`: its native callback placed them for one physics step later (the prediction
        for the step that follows a step), which sheared every contact by ``phi_dot x timestep``
        of azimuth at the next collision (Table 1, 5 rad/s, an ``mj_forward`` after every interval:
        ``phi`` 35 % short after 0.5 s). The Python update is exact for the current state."""
        self._stale = True
        self._place_walls(0.0)
        self._counter_end = self._ud[self._counter]

    def _fail(self, msg: str, cause: str, t: float | None = None) -> None:
        t = float(self.data.time if t is None else t)
        self._failed = SimulationFailure(f"t = {t:.4f} s: {msg}", time=t, cause=cause)
        raise self._failed

    def _fail_diverged(self, t_start: float) -> None:
        """A MuJoCo warning: ``diverged``, at the physics step that raised it.

        On a non-finite or huge ``qpos``, ``qvel`` or ``qacc`` MuJoCo resets the data (time 0,
        the model's ``qpos0``) and steps on, so after ``n`` physics steps of which ``k`` ran before
        the bad one, ``data.time = (n - k) timestep``: the divergence was at ``t_start + k
        timestep = t_start + control_dt - data.time`` (with several resets in one interval, the
        last)."""
        d = self.data
        names = [mujoco.mjtWarning(i).name for i, w in enumerate(d.warning) if w.number]
        reset = [(mujoco.mjtWarning(i).name, d.warning[i].lastinfo) for i in self._reset_warnings
                 if d.warning[i].number]
        t = float(d.time)
        detail = ""
        if reset and not self.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_AUTORESET:
            k = self.nstep - round(t / self.timestep)   # physics steps before the bad one
            t = t_start + min(max(k, 0), self.nstep) * self.timestep
            name, dof = reset[0]
            detail = (f" ({name} at dof {dof}: MuJoCo reset the data, which is no longer the run's; "
                      f"the state before t = {t:.4f} s is)")
        self._fail(f"MuJoCo warning(s) {', '.join(names)}{detail}", "diverged", t)

    def _sample_whirl(self) -> None:
        """Record the transverse amplitude ``sqrt(x^2 + y^2 + L^2 (theta_x^2 + theta_y^2))`` of the
        stator (offset from the pipe axis and tilt, ``L`` the ring spacing: about the rotor ring's
        offset) every ``_whirl_every`` intervals; mark the onset of a whirl when it exceeds
        ``whirl_amplitude`` while the rotor turns and the amplitude grows."""
        self._whirl_countdown = self._whirl_every
        q, a = self._q_mv, self._adr_stator_q
        x, y, w, qx, qy = q[a], q[a + 1], q[a + 3], q[a + 4], q[a + 5]
        s = 2.0 if w >= 0.0 else -2.0            # small-angle rotation vector of the quaternion
        L = self._ring_spacing
        amp = math.sqrt(x * x + y * y + L * L * s * s * (qx * qx + qy * qy))
        samples = self._whirl_samples
        samples.append((self.data.time, math.log(max(amp, 1e-300))))
        if len(samples) > 400:
            del samples[:200]
        if self._whirl_since is None and amp > self.whirl_amplitude and abs(self._v_mv[self._adr_x[1]]) > 0.1:
            growth, span = self._whirl_growth()
            if growth > 0.0:
                self._whirl_since = float(self.data.time)
                self._whirl_info = (amp, growth, span)

    def _whirl_growth(self, efolds: float = 3.0) -> tuple[float, float]:
        """Least-squares slope of ``log(amplitude)`` [1/s] over the last recorded samples that rise
        (within 5 %) and lie within ``efolds`` e-folds below the last one, and the time span they
        cover [s]; (0, 0) with fewer than 3."""
        samples = self._whirl_samples
        top = samples[-1][1]
        k = len(samples) - 1
        while k > 0 and samples[k - 1][1] > top - efolds and samples[k - 1][1] < samples[k][1] + 0.05:
            k -= 1
        window = samples[k:]
        if len(window) < 3:
            return 0.0, 0.0
        t, lg = np.array(window).T
        return float(np.polyfit(t, lg, 1)[0]), float(t[-1] - t[0])

    def _fail_first_cause(self, msg: str, cause: str) -> None:
        """Fail with the first physical cause: a whirl that had grown beyond ``whirl_amplitude``
        before (``unstable``), else a slip already beyond its limit when a wheel lost the wall
        (``slip``), else ``cause``."""
        whirl, slip = self._whirl_since, self._slip_since
        if whirl is not None and (slip is None or whirl <= slip):
            # the growth over the last two e-folds before the failure, where the whirl outgrows the
            # sag and the start-up transients (Table 3, 20 rad/s: 9.39 1/s; linearisation 9.37)
            self._sample_whirl()
            growth, span = self._whirl_growth(2.0)
            self.whirl_growth = growth
            self._fail(f"unstable: the stator's offset and tilt grew at {growth:.3g} 1/s (fit over {span:.2f} s) "
                       f"beyond {self.whirl_amplitude * 1e3:.3g} mm at t = {whirl:.4f} s; then {msg}", "unstable")
        if cause == "lost_wall" and slip is not None:
            self._fail(f"screw slip beyond its limit since t = {slip:.4f} s; then {msg}", "slip")
        self._fail(msg, cause)

    # ------------------------------------------------------------------------------------------
    @property
    def t(self) -> float:
        return float(self.data.time)

    @property
    def state(self) -> np.ndarray:
        return np.array(self.state_tuple())

    def state_tuple(self) -> tuple[float, float, float, float]:
        """Current state as four floats (what :attr:`state` holds)."""
        q, v, a = self._q_mv, self._v_mv, self._adr_x
        return q[a[0]], v[a[1]], q[a[2]], v[a[3]]

    def sample(self) -> tuple[tuple[float, float, float, float], float, float, float]:
        """``(state, z, z_dot, drag_force)`` as floats (see :meth:`Plant.sample`)."""
        q, v, a = self._q_mv, self._v_mv, self._adr_x
        return (q[a[0]], v[a[1]], q[a[2]], v[a[3]]), q[self._adr_z], v[self._adr_zd], self.plugin.force

    @property
    def z(self) -> float:
        """Axial position of the stator origin [m]."""
        return float(self.data.qpos[self.idx.stator_qpos + 2])

    @property
    def z_dot(self) -> float:
        """Axial velocity of the stator [m/s] (the freejoint's linear velocity is in world axes)."""
        return float(self.data.qvel[self.idx.stator_dof + 2])

    def normal_forces(self) -> np.ndarray:
        """Wheel normal forces (6,) [N]: rotor wheels 0..2, stator wheels 0..2 (last physics step)."""
        return self.data.sensordata[self.idx.sensor_contact + 1].copy()

    def steer_angles(self) -> np.ndarray:
        """The three steering joint angles (3,) [rad]."""
        return self.data.qpos[self.idx.steer_qpos].copy()

    def channels(self) -> dict[str, float]:
        """``z``, ``z_dot``, ``drag_force`` and every channel of :mod:`pipesim.plants.mujoco_channels`, now."""
        out = {"z": self.z, "z_dot": self.z_dot, "drag_force": float(self.plugin.force)}
        out.update(current_channels(self))
        return out

    def events(self, t: np.ndarray, channels) -> list[dict]:
        """The run's events (:func:`pipesim.plants.mujoco_events.detect_events`) from its channels."""
        from pipesim.plants.mujoco_events import detect_events

        ix = self.idx
        spring = self.model.qpos_spring[np.concatenate([ix.rotor_slide_qpos, ix.stator_slide_qpos])]
        return detect_events(self.pipe, self.params, t, channels, slide_spring=spring, motor_limit=self.motor_limit,
                             stuck_speed=self.stuck_speed, stuck_time=self.stuck_time)

    def recorder(self):
        """A :class:`~pipesim.plants.mujoco_channels.MujocoChannelRecorder` of this plant."""
        return MujocoChannelRecorder(self)

    def describe(self) -> dict:
        c = self.contact
        return {
            "plant": self.name, "control_dt": self.control_dt, "timestep": self.timestep,
            "substeps": self.nstep, "pipe": self.pipe.as_dict(), "gravity": self.gravity,
            "seated": self.pipe.seated_summary(self.params),
            "wall_update": self.wall_update, "wall_normal": self.wall_normal, "load_update": self.load_update,
            "contact": {"timeconst": c.timeconst, "dampratio": c.dampratio, "impratio": c.impratio,
                        "noslip_iterations": c.noslip_iterations, "equality_timeconst": c.equality_timeconst},
            "actuator_limits": self.model.actuator_forcerange[:2].tolist() if self._act_limited else None,
            "tyre": self.tyre.describe() if self.tyre is not None else {"law": "rigid"},
            **({"motor_limits": {**self._motor.describe(), "saturated_intervals": list(self.saturated)}}
               if self._motor is not None else {}),
            "failure_thresholds": {"lost_wall_fraction": self.lost_wall_fraction, "slip_abs": self.slip_abs,
                                   "slip_rel": self.slip_rel, "slip_time": self.slip_time,
                                   "whirl_amplitude": self.whirl_amplitude},
            "settle_time": self.settle_time, "whirl_seed": self.whirl_seed, "axle_friction_law": self.axle_friction_law,
            "wall_tilt": self.wall_tilt, "stop_on": list(self.stop_on),
            "stuck": {"speed": self.stuck_speed, "time": self.stuck_time, "torque_limit": self.motor_limit},
            "loads": self.plugin.describe()["loads"],
            "params": self.params.name,
            "mujoco_warnings": _WARNINGS[getattr(self, "_warnings_from", 0):],
        }
