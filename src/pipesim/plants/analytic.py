"""The analytic plant: an :class:`~pipesim.dynamics.AnalyticModel` plus loads, integrated between samples.

State integrated: ``y = (phi, phi', alpha, alpha', z)`` with ``z' = R tan(alpha) phi'``. Over one
control interval the input is held (ZOH) and the loads are evaluated at every integrator stage
(``q_ext = R tan(alpha) F_axial + Q``, see :mod:`pipesim.loads.evaluate`).

Integrators (``integrator=``):

* ``"rk4"``: classical fixed-step Runge-Kutta with ``substeps`` steps per control interval,
  written on Python floats for a single run and on numpy arrays for a batch ``(n, 4)``.
  Default ``substeps``: at least ceil(control_dt / 2.5e-4), and enough that ``h lambda <= 2``
  (:data:`MAX_STIFF_STEP`; RK4 is stable for ``h lambda < 2.78`` on the real axis) for the
  model's two stiff laws: the smoothed axle friction ``T_f tanh(phi'/omega_f)``, whose rate near
  ``phi' = 0`` is ``T_f |sin alpha| / (omega_f m_phi)`` (``friction_rate``: 1.21e4 1/s on Table 1,
  1.07e4 on Table 3, so 7 and 6 substeps at 1 kHz), and the contact patches' scrub creep
  ``Gamma T_sc / (omega_s m_alpha)`` (``scrub_rate``). The other rates of the corrected model are
  below 1e3 1/s. A smaller ``omega_f`` raises the friction rate and the default with it: with
  ``omega_f`` = 1e-3 and the former fixed 4 substeps (``h lambda`` = 27) SMC on the ADAMS study
  tracked to 1.4e-4 rad RMS where the resolved plant gives 9.3e-3.
* ``"LSODA"``, ``"Radau"``, ``"BDF"``, ``"RK45"``, ``"DOP853"``: ``scipy.integrate.solve_ivp``
  over each control interval (``rtol``, ``atol``), single runs only.

Defaults: ``rk4`` for the corrected model (non-stiff apart from the friction, fast, meets the
speed target); ``LSODA`` for the paper model, whose coupling between ``phi'`` and ``alpha'`` is
extremely stiff (``alpha''`` of order 5e7 rad/s^2 at a typical state on Table 1; the
linearisation has eigenvalues near +-1.3e5 i 1/s), which a fixed 0.25 ms step cannot follow.
That ringing is not damped, so even LSODA must resolve it: under a 1 kHz zero-order hold the
paper-model plant runs 40 to 60 times slower than real time, and its sampled loop tracks
poorly (the hold cannot cancel a 20 kHz mode). With :meth:`AnalyticPlant.step_feedback`
(continuous feedback, ``simulate(..., hold="continuous")``) a controller built on the same
model cancels the coupling at every stage and either integrator is fast.

Radius profile (:meth:`AnalyticPlant.in_profile`, single runs): the model is the robot seated at
the local radius ``rho`` of the rotor ring, ``z + ring_spacing``, re-seated at the start of every
control interval in which that radius changed (``R -> rho`` in the kinematics and inertias,
``F_N -> F_N + k (R_nominal - rho)`` in Eq. 13's friction, so the friction follows the spring).
Quasi-static in ``rho``: the terms of ``d rho / dt`` (the legs' radial motion, the axial push
of the cone on the wheels) are not in the equations; deposits and weld beads, which need wall
geometry, are refused.

Friction zones (:meth:`AnalyticPlant.set_friction_zones`, corrected model, single runs): the
equations keep every wheel rolling without slip, whatever the wall's coefficient, so a zone
cannot change the motion; what it changes is whether that motion is possible. At the start of
every control interval (the row ``t_k, x_k, u_k``) the plant computes the wall force each wheel
must transmit and fails with cause ``slip`` where one exceeds ``mu F_N`` (``mu`` of the zone under
the wheel, :meth:`~pipesim.pipe.Pipe.wall_friction_at`, the robot's ``wall_friction`` outside
zones; ``F_N + k (R - rho)`` at that ring's local radius): a rotor wheel carries, across its
rolling direction, ``|M_e z'' + M g_ax - F_ax| / (Gamma cos(alpha))`` (the axial force that
drives the robot, with ``z'' = R (tan(alpha) phi'' + sec^2(alpha) alpha' phi')`` from the
equations), a stator wheel, around the pipe, ``|T_m - K_f phi' - T_f| / (Gamma R)`` (the motor's
reaction, less the rotor hinge's damping and Eq. 13 friction, that holds the stator from
turning). The wheels' own spin inertia along their rolling direction is left out. Channels:
``wall_friction_<wheel>`` (the coefficient under each wheel) and ``friction_need_rotor``,
``friction_need_stator`` (force needed over ``F_N``: the coefficient rolling needs). Without
zones nothing is checked.

With motor limits in the parameters (:mod:`pipesim.dynamics.actuators`) every input is clipped to
the motors' torque-speed band at the interval's start state and the intervals at the band's edge
are counted (``saturated``, and in :meth:`describe`); the runner
records each clipped sample too.

The run fails (:class:`~pipesim.errors.SimulationFailure`) when the state stops being finite or
``|alpha|`` reaches ``alpha_limit`` (default pi/2 - 1e-3 rad: the screw's singularity). In a
batch such a member is frozen at its last state and reported by :meth:`AnalyticPlant.take_faults`;
the other members go on.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from pipesim.checks import check_instance, check_number
from pipesim.loads.laws import Load, check_loads
from pipesim.errors import ConfigError, SimulationFailure
from pipesim.loads.evaluate import array_load_fn, scalar_load_fn
from pipesim.plants.base import ChannelRecorder, Plant

__all__ = ["AnalyticPlant", "INTEGRATORS", "DEFAULT_MAX_RK4_STEP"]

INTEGRATORS = ("rk4", "LSODA", "Radau", "BDF", "RK45", "DOP853")
#: Most RK4 steps per control interval a user may ask for (substeps=1e9 would run for days).
MAX_SUBSTEPS = 100_000
DEFAULT_MAX_RK4_STEP = 2.5e-4
#: Largest ``h lambda`` the default substeps allow for the model's stiff laws (RK4's real-axis
#: stability limit is 2.785; 2 leaves the creep damped, not ringing).
MAX_STIFF_STEP = 2.0


class AnalyticPlant(Plant):
    """Analytic plant (see module docstring).

    Parameters
    ----------
    model : AnalyticModel
        The plant's equations (``corrected`` or ``paper``).
    loads : sequence of Load
        Loads acting on the plant (drag, disturbances).
    control_dt : float
        Length of one :meth:`step` [s].
    integrator : str or None
        One of :data:`INTEGRATORS`; None picks ``rk4`` for the corrected model and ``LSODA``
        otherwise.
    substeps : int or None
        RK4 steps per control interval; None: ceil(control_dt / 2.5e-4).
    rtol, atol : float
        Tolerances of the ``solve_ivp`` integrators.
    alpha_limit : float
        ``|alpha|`` at which the run is stopped as singular [rad].
    """

    name = "analytic"

    def __init__(self, model, *, loads: Sequence[Load] = (), control_dt: float = 1e-3,
                 integrator: str | None = None, substeps: int | None = None,
                 rtol: float = 1e-9, atol: float = 1e-11, alpha_limit: float = math.pi / 2 - 1e-3):
        from pipesim.dynamics.base import AnalyticModel

        check_instance(model, "AnalyticPlant(model=...)", AnalyticModel,
                       "an analytic model (e.g. make_model('corrected', params))")
        control_dt = check_number(control_dt, "AnalyticPlant(control_dt=...)", positive=True)
        if not isinstance(loads, (str, bytes, Load)) and isinstance(loads, (list, tuple)):
            loads = [ld for ld in loads if ld is not None]      # "no load" entries
        loads = check_loads(loads, "AnalyticPlant(loads=...)")
        if integrator is None:
            integrator = "rk4" if model.name == "corrected" else "LSODA"
        if integrator not in INTEGRATORS:
            raise ConfigError(f"integrator must be one of {', '.join(INTEGRATORS)}, got {integrator!r}")
        if substeps is not None and isinstance(substeps, int) and substeps > MAX_SUBSTEPS:
            raise ConfigError(f"substeps must be at most {MAX_SUBSTEPS} RK4 steps per control interval (finer is "
                              f"round-off, and hours of CPU), got {substeps!r}")
        if substeps is None:
            substeps = max(1, math.ceil(control_dt / DEFAULT_MAX_RK4_STEP - 1e-9))
            # the stiff laws: the axle friction's creep near phi' = 0 and the contact patches' scrub
            # creep (up to 4e4 1/s without motor armature): keep h lambda <= MAX_STIFF_STEP
            rate = max(getattr(model, "friction_rate", 0.0), getattr(model, "scrub_rate", 0.0))
            if rate > 0:
                substeps = max(substeps, math.ceil(control_dt * rate / MAX_STIFF_STEP - 1e-9))
        if not (isinstance(substeps, int) and substeps >= 1):
            raise ConfigError(f"substeps must be an integer >= 1, got {substeps!r}")
        self.model = model
        self.pipe = model.pipe           # the model's pipe (it represents the pipe or refused it)
        self.params = model.nominal_params   # as given (the model holds the robot seated in the pipe)
        self.loads = tuple(ld for ld in loads if ld is not None)
        self.control_dt = float(control_dt)
        self.integrator = integrator
        self.substeps = substeps
        self.rtol, self.atol = float(rtol), float(atol)
        self.alpha_limit = float(alpha_limit)
        self._R = model.params.pipe_radius
        # the model's equations once for floats and arrays: (m_phi, h_phi, h_alpha); m_alpha constant
        self._model_terms = model._terms
        self._screw = model._screw_speed     # z' (Eq. 1, with the tyres' creep where the model has it)
        self._m_alpha = float(model.mass(np.zeros(4))[1])
        self._sload = scalar_load_fn(self.loads, model)
        self._aload = array_load_fn(self.loads, model)
        self._load_fns = {math: self._sload, np: self._aload} if self._sload is not None else None
        self._profile = None       # (pipe, seat(rho) -> model, cache) in a radius profile
        self._zones = None         # friction-zone rows (set_friction_zones)
        self._need_rows: list[tuple] = []
        self._yb: list[np.ndarray] = []
        self._y: list[float] | np.ndarray = [0.0] * 5
        self._batch = False
        self._frozen = np.zeros(0, dtype=bool)
        self._faults: list[tuple[np.ndarray, float, str]] = []
        self._t = 0.0
        self._k = 0
        self._t0 = 0.0
        # the parameters' motor band (pipesim.dynamics.actuators), applied to every input and counted
        from pipesim.dynamics.actuators import MotorLimits

        self._motor = MotorLimits(model.params) if model.params.has_motor_limits else None
        self.saturated = [0, 0]
        #: right-hand-side evaluations since reset: the deterministic measure of the work done, for
        #: the step budget of simulate(); RK4 makes 4 per substep, solve_ivp reports its own; a batch
        #: counts them per member (every member of a batch does the same work per interval)
        self.work = 0

    @classmethod
    def in_profile(cls, model_name: str, params, pipe, *, gravity: bool = True, **kwargs) -> "AnalyticPlant":
        """The plant of ``model_name`` in a ``pipe`` with a radius profile (module docstring)."""
        from pipesim.dynamics import make_model

        pipe.refuse_features("the analytic plant", "a straight pipe, a radius profile and friction zones "
                             "(no wall geometry)", allowed=("radius_profile", "friction_zones"))
        pipe.check_for(params)

        def seated(rho: float):
            return make_model(model_name, params, pipe=type(pipe)(inclination=pipe.inclination, radius=rho),
                              gravity=gravity)

        plant = cls(seated(pipe.radius_at(params, params.ring_spacing)), **kwargs)
        plant.pipe = pipe
        plant._profile = (pipe, seated, {})
        return plant

    def set_friction_zones(self, pipe) -> None:
        """Check the friction cone of every wheel against ``pipe``'s friction zones at every
        control interval (module docstring); ``pipe`` becomes the plant's pipe (its radius and
        profile must be the model's)."""
        if not pipe.friction_zones:
            return
        if self.model.name != "corrected":
            raise ConfigError(f"friction zones need the corrected model (its wall forces), got the {self.model.name!r} "
                              "model")
        pipe.check_for(self.params)
        self.pipe = pipe
        self._zones = [zn.as_row() for zn in pipe.friction_zones]

    def _friction_need(self, t, x, z, u0):
        """``(need_rotor, need_stator, mu (6,))`` at the row ``t, x, z`` with ``T_m = u0`` held:
        the largest force over ``F_N`` among the rotor and the stator wheels, and the coefficient
        under each wheel (rotor 0..2 then stator 0..2)."""
        from pipesim.pipe import zone_friction_scalar

        phi, phid, a, ad = x
        model, p = self.model, self.params
        ppr, aar, _ = self._deriv(t, phi, phid, a, ad, (math, u0, 0.0))
        R = self._R
        sec = 1.0 / math.cos(a)
        zdd = R * (math.tan(a) * ppr + sec * sec * ad * phid)
        fax = self._sload(t, phid, a, ad, 0.0)[2] if self._sload is not None else 0.0
        gam = p.n_wheels
        f_rotor = abs(model._Me * zdd + model._M * model.axial_gravity - fax) * sec / gam
        f_stator = abs(u0 - model._Kf * phid - model._Tf_max * abs(math.sin(a)) * math.tanh(phid / model.friction_velocity)) / (gam * R)
        z_r = z + p.ring_spacing
        if self.pipe.radius_profile:
            rho_r, rho_s = (float(v) for v in self.pipe.radius_at(p, np.array([z_r, z])))
        else:
            rho_r = rho_s = self.pipe.radius_for(p)
        fn_r = p.normal_force + p.spring_stiffness * (p.pipe_radius - rho_r)
        fn_s = p.normal_force + p.spring_stiffness * (p.pipe_radius - rho_s)
        rows, base = self._zones, p.wall_friction
        mu = np.array([zone_friction_scalar(rows, base, z_r, phi + 2.0 * math.pi * k / 3.0, rho_r) for k in range(3)]
                      + [zone_friction_scalar(rows, base, z, 2.0 * math.pi * k / 3.0, rho_s) for k in range(3)])
        return f_rotor / fn_r, f_stator / fn_s, mu

    def _check_friction(self, x, u0) -> None:
        """The friction cone at the row that starts this interval (module docstring)."""
        t, z = self._t, self._y[4]
        nr, ns, mu = self._friction_need(t, x, z, u0)
        self._need_rows.append((nr, ns, *mu.tolist()))
        for k in range(6):
            need = nr if k < 3 else ns
            if need > mu[k]:
                wheel = f"rotor wheel {k}" if k < 3 else f"stator wheel {k - 3}"
                zk = z + (self.params.ring_spacing if k < 3 else 0.0)
                where = next((f"friction_zones[{j}]" for j, zn in enumerate(self.pipe.friction_zones)
                              if abs(zk - zn.z) <= 0.5 * zn.length and mu[k] != self.params.wall_friction),
                             "the wall")
                raise SimulationFailure(
                    f"t = {t:.4f} s: {wheel} needs a friction coefficient of {need:.4g} to roll without slip, "
                    f"{where} gives {mu[k]:.4g} at z = {zk:.4g} m: the robot slips, which the no-slip model "
                    "cannot follow", time=t, cause="slip")

    def recorder(self):
        """In a pipe with friction zones, a recorder of their channels (module docstring); else None."""
        return _ZoneRecorder(self) if self._zones is not None and not self._batch else None

    def _follow_profile(self) -> None:
        """Re-seat the model at the rotor ring's local radius (models cached by radius, 1e-7 m)."""
        pipe, seated, cache = self._profile
        rho = round(pipe.radius_at(self.params, self._y[4] + self.params.ring_spacing), 7)
        if rho == round(self._R, 7):
            return
        model = cache.get(rho)
        if model is None:
            model = cache[rho] = seated(rho)
        self.model = model
        self._R = model.params.pipe_radius
        self._model_terms = model._terms
        self._screw = model._screw_speed     # z' (Eq. 1, with the tyres' creep where the model has it)
        self._m_alpha = float(model.mass(np.zeros(4))[1])
        self._sload = scalar_load_fn(self.loads, model)
        self._load_fns = {math: self._sload, np: self._aload} if self._sload is not None else None

    # -- interface ------------------------------------------------------------------------------
    def reset(self, x0, *, z0=0.0, t0: float = 0.0) -> None:
        """``x0`` (4,) for one run or (n, 4) for a batch; ``z0`` a float or (n,)."""
        x0 = np.asarray(x0, dtype=float)
        if x0.shape[-1:] != (4,) or x0.ndim not in (1, 2):
            raise ConfigError(f"x0 must have shape (4,) or (n, 4), got {x0.shape}")
        if not np.all(np.isfinite(x0)):
            raise ConfigError(f"x0 must be finite, got {x0.tolist()}")
        if np.any(np.abs(x0[..., 2]) >= self.alpha_limit):
            raise ConfigError(f"x0 alpha must satisfy |alpha| < {self.alpha_limit:.4f} rad, got {x0[..., 2].tolist()}")
        self._batch = x0.ndim == 2
        if self._batch:
            if self.integrator != "rk4":
                raise ConfigError(f"a batch of states needs integrator 'rk4', got {self.integrator!r}")
            z = np.broadcast_to(np.asarray(z0, dtype=float), (x0.shape[0],))
            if self._zones is not None:
                raise ConfigError("the analytic plant runs friction zones as single runs only, not as a batch")
            self._yb = [np.ascontiguousarray(x0[:, j]) for j in range(4)] + [z.copy()]
            self._frozen = np.zeros(x0.shape[0], dtype=bool)
            self._faults = []
        else:
            self._y = [*map(float, x0), float(z0)]
            if self._profile is not None:
                self._follow_profile()
        self._t0 = float(t0)
        self._need_rows = []
        self._k = 0
        self.work = 0
        self.saturated = [0, 0]
        self._t = float(t0)

    @property
    def t(self) -> float:
        return self._t

    @property
    def batch(self) -> bool:
        """Whether the plant holds a batch of states."""
        return self._batch

    @property
    def state(self) -> np.ndarray:
        if self._batch:
            return np.stack(self._yb[:4], axis=-1)
        return np.array(self._y[:4])

    def state_tuple(self) -> tuple[float, float, float, float]:
        """Current state of a single run as four floats (fast path)."""
        y = self._y
        return y[0], y[1], y[2], y[3]

    def channels(self) -> dict:
        """``z`` [m], ``z_dot`` [m/s], ``drag_force`` [N along +z] (floats, or (n,) for a batch)."""
        if self._batch:
            phi, phid, a, ad, z = self._yb
            f = np.zeros_like(phid)
            if self._aload is not None:
                # m_phi only scales the direct generalized forces, not the axial force: pass 0
                f = f + self._aload(self._t, phid, a, ad, 0.0)[2]
            return {"z": z.copy(), "z_dot": self._screw(np, phid, a), "drag_force": f}
        _, z, zd, f = self.sample()
        return {"z": z, "z_dot": zd, "drag_force": f}

    def sample(self) -> tuple[tuple[float, float, float, float], float, float, float]:
        """``(x, z, z_dot, drag_force)`` of a single run as floats (see :meth:`Plant.sample`)."""
        if self._batch:
            raise ConfigError("sample() reads a single run; a batch has state and channels()")
        y = self._y
        zd = self._screw(math, y[1], y[2])
        f = 0.0
        if self._sload is not None:
            # m_phi only scales the direct generalized forces, not the axial force: pass 0
            f = self._sload(self._t, y[1], y[2], y[3], 0.0)[2]
        return (y[0], y[1], y[2], y[3]), y[4], zd, f

    def step(self, u) -> None:
        if self._batch:
            if self._profile is not None:
                raise ConfigError("the analytic plant runs a radius profile as single runs only, not as a batch")
            self._step_batch(u)
            return
        else:
            if self._profile is not None:
                self._follow_profile()
            u0, u1 = float(u[0]), float(u[1])
            if self._motor is not None:
                u0, u1, s0, s1 = self._motor.clip_scalar(self._y, (u0, u1))
                self.saturated[0] += s0
                self.saturated[1] += s1
            if self._zones is not None:
                self._check_friction(self._y[:4], u0)

            def integrate(t0):
                self._y = (self._rk4(self._y, t0, self._deriv, (math, u0, u1)) if self.integrator == "rk4"
                           else self._ivp(u0, u1, t0))
                return self._single_checks()
        if self.integrator == "rk4":
            self.work += 4 * self.substeps
        self._advance(integrate)

    def _step_batch(self, u) -> None:
        """One interval of the batch; a member that diverges or reaches the singular limit is
        frozen at its last state and reported by :meth:`take_faults`, the others go on."""
        t0 = self._t
        ub = np.array(np.broadcast_to(np.asarray(u, dtype=float), (self._yb[1].shape[0], 2)))
        frozen = self._frozen
        ub[frozen] = 0.0                       # a frozen member's input may be NaN: keep the arithmetic quiet
        if self._motor is not None:
            ub = self._motor.apply_array(np.stack(self._yb[:4], axis=-1), ub)
            edge = self._motor.at_edge_array(np.stack(self._yb[:4], axis=-1), ub) & ~frozen[:, None]
            self.saturated[0] += int(np.count_nonzero(edge[:, 0]))
            self.saturated[1] += int(np.count_nonzero(edge[:, 1]))
        old = self._yb
        with np.errstate(all="ignore"):
            new = self._rk4_batch(ub, t0)
        self.work += 4 * self.substeps          # per member: what each member's run alone counts
        self._k += 1
        self._t = self._t0 + self._k * self.control_dt
        finite = np.logical_and.reduce([np.isfinite(v) for v in new])
        singular = finite & (np.abs(new[2]) >= self.alpha_limit)
        for mask, when, cause in ((~finite & ~frozen, t0, "non-finite state (divergence)"),
                                  (singular & ~frozen, self._t, "alpha reached the singular limit")):
            if mask.any():
                self._faults.append((np.flatnonzero(mask), float(when), cause))
        keep = frozen | ~finite | singular
        if keep.any():
            new = [np.where(keep, o, v) for o, v in zip(old, new)]
            self._frozen = keep
        self._yb = new

    def freeze(self, members) -> None:
        """Stop advancing the batch members ``members`` (a bool mask (n,) or indices): their state
        stays as it is (used when their controller output became non-finite)."""
        if not self._batch:
            raise ConfigError("freeze() applies to a batch of states")
        self._frozen = self._frozen.copy()
        self._frozen[members] = True

    def take_faults(self) -> list[tuple[np.ndarray, float, str]]:
        """``[(member indices, time [s], cause), ...]`` of the batch members that failed since the
        last call (each member once: it is frozen from then on)."""
        out, self._faults = self._faults, []
        return out

    def step_feedback(self, law) -> None:
        """Advance one control interval with the input re-evaluated at every integrator stage.

        ``law(t, x) -> (T_m, T_s)`` with ``x`` a 4-tuple of floats. This is continuous-time
        feedback (the controller inside the integrator, as in a variable-step Simulink loop),
        offered beside the zero-order hold of :meth:`step` to separate sampling effects from
        model effects. Single runs only.
        """
        if self._profile is not None:
            self._follow_profile()
        if self._batch:
            raise ConfigError("continuous feedback (step_feedback) is for single runs, not batches")
        if self._motor is not None:       # the band at every stage (not counted: stages are not samples)
            law = (lambda band, inner: (lambda t, x: band(x, inner(t, x))))(self._motor.apply_scalar, law)
        if self._zones is not None:
            y = self._y
            self._check_friction(y[:4], float(law(self._t, (y[0], y[1], y[2], y[3]))[0]))

        def integrate(t0):
            self._y = (self._rk4(self._y, t0, self._deriv_law, law, stage_phi=True) if self.integrator == "rk4"
                       else self._ivp(None, None, t0, law=law))
            return self._single_checks()
        if self.integrator == "rk4":
            self.work += 4 * self.substeps
        self._advance(integrate)

    def _single_checks(self) -> tuple[bool, float]:
        ok = all(math.isfinite(v) for v in self._y)
        return ok, (abs(self._y[2]) if ok else float("nan"))

    def _advance(self, integrate) -> None:
        """Run ``integrate(t0) -> (finite, max |alpha|)`` over one interval, advance the clock and
        turn a divergence or the singular limit into a :class:`SimulationFailure`."""
        t0 = self._t
        try:
            ok, amax = integrate(t0)
        except (ValueError, OverflowError, ZeroDivisionError) as exc:
            # math.sin(inf) and friends: the state ran away inside the interval
            self._k += 1
            self._t = self._t0 + self._k * self.control_dt
            raise SimulationFailure(f"state diverged between t = {t0:.6g} s and {self._t:.6g} s ({exc})",
                                    time=t0, cause="non-finite state (divergence)") from None
        self._k += 1
        self._t = self._t0 + self._k * self.control_dt
        if not ok:
            raise SimulationFailure(f"state became non-finite between t = {t0:.6g} s and {self._t:.6g} s",
                                    time=t0, cause="non-finite state (divergence)")
        if amax >= self.alpha_limit:
            raise SimulationFailure(
                f"|alpha| reached {amax:.4f} rad >= {self.alpha_limit:.4f} rad (screw singular at pi/2) "
                f"by t = {self._t:.6g} s", time=self._t, cause="alpha reached the singular limit")

    def describe(self) -> dict:
        d = super().describe()
        d.update({"model": self.model.describe(), "pipe": self.pipe.as_dict(),
                  "seated": self.pipe.seated_summary(self.params), "integrator": self.integrator,
                  "substeps": self.substeps if self.integrator == "rk4" else None,
                  "rtol": self.rtol if self.integrator != "rk4" else None,
                  "atol": self.atol if self.integrator != "rk4" else None,
                  "alpha_limit": self.alpha_limit, "loads": [ld.describe() for ld in self.loads]})
        if self._motor is not None:
            d["motor_limits"] = {**self._motor.describe(), "saturated_intervals": list(self.saturated)}
        return d

    # -- right-hand sides -----------------------------------------------------------------------
    def _deriv(self, t, phi, phid, a, ad, arg):
        """``(phi'', alpha'', z')`` for the input held over the interval, ``arg = (ops, T_m, T_s)``:
        floats with ``ops`` = :mod:`math` (single run), (n,) arrays with numpy (batch). ``phi`` is
        unused (cyclic) but passed, as to every right-hand side of :meth:`_rk4`."""
        ops, u0, u1 = arg
        m_phi, h_phi, h_a = self._model_terms(ops, phid, a, ad)
        r0 = u0 - h_phi
        r1 = u1 - h_a
        if self._load_fns is not None:
            qp, qa, _ = self._load_fns[ops](t, phid, a, ad, m_phi)
            r0 = r0 + qp
            r1 = r1 + qa
        return r0 / m_phi, r1 / self._m_alpha, self._screw(ops, phid, a)

    def _deriv_law(self, t, phi, phid, a, ad, law):
        """:meth:`_deriv` with the input of the feedback law ``law(t, x)`` at the stage's state."""
        u = law(t, (phi, phid, a, ad))
        return self._deriv(t, phi, phid, a, ad, (math, u[0], u[1]))

    def _rk4(self, y, t0, deriv, arg, *, stage_phi: bool = False):
        """Classical RK4 over one control interval in ``substeps`` steps.

        ``y = [phi, phi', alpha, alpha', z]`` as floats (single run) or (n,) arrays (batch, the
        same arithmetic elementwise); ``deriv(t, phi, phi', alpha, alpha', arg)`` gives
        ``(phi'', alpha'', z')``. ``phi`` enters no right-hand side but a feedback law's: only
        with ``stage_phi`` are the stages' ``phi`` computed (else the step's start is passed).
        Returns the new ``y``.
        """
        phi, phid, a, ad, z = y
        h = self.control_dt / self.substeps
        t = t0
        f2 = f3 = f4 = phi
        for _ in range(self.substeps):
            k1p, k1a, k1z = deriv(t, phi, phid, a, ad, arg)
            p2, b2, a2 = phid + 0.5 * h * k1p, a + 0.5 * h * ad, ad + 0.5 * h * k1a
            if stage_phi:
                f2 = phi + 0.5 * h * phid
            k2p, k2a, k2z = deriv(t + 0.5 * h, f2, p2, b2, a2, arg)
            p3, b3, a3 = phid + 0.5 * h * k2p, a + 0.5 * h * a2, ad + 0.5 * h * k2a
            if stage_phi:
                f3 = phi + 0.5 * h * p2
            k3p, k3a, k3z = deriv(t + 0.5 * h, f3, p3, b3, a3, arg)
            p4, b4, a4 = phid + h * k3p, a + h * a3, ad + h * k3a
            if stage_phi:
                f4 = phi + h * p3
            k4p, k4a, k4z = deriv(t + h, f4, p4, b4, a4, arg)
            phi = phi + h / 6.0 * (phid + 2.0 * p2 + 2.0 * p3 + p4)
            a = a + h / 6.0 * (ad + 2.0 * a2 + 2.0 * a3 + a4)
            z = z + h / 6.0 * (k1z + 2.0 * k2z + 2.0 * k3z + k4z)
            phid = phid + h / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p)
            ad = ad + h / 6.0 * (k1a + 2.0 * k2a + 2.0 * k3a + k4a)
            t += h
            f2 = f3 = f4 = phi
        return [phi, phid, a, ad, z]

    def _rk4_batch(self, u, t0):
        """RK4 on the batch, state held as five contiguous (n,) arrays; ``u`` (n, 2) or (2,)."""
        u = np.broadcast_to(u, (self._yb[1].shape[0], 2))
        u0, u1 = np.ascontiguousarray(u[:, 0]), np.ascontiguousarray(u[:, 1])
        return self._rk4(self._yb, t0, self._deriv, (np, u0, u1))

    def _ivp(self, u0, u1, t0, *, law=None):
        from scipy.integrate import solve_ivp

        d = self._deriv

        if law is None:
            def fun(t, y):
                ap, aa, zd = d(t, y[0], y[1], y[2], y[3], (math, u0, u1))
                return [y[1], ap, y[3], aa, zd]
        else:
            def fun(t, y):
                uu = law(t, (y[0], y[1], y[2], y[3]))
                ap, aa, zd = d(t, y[0], y[1], y[2], y[3], (math, uu[0], uu[1]))
                return [y[1], ap, y[3], aa, zd]

        sol = solve_ivp(fun, (t0, t0 + self.control_dt), self._y, method=self.integrator,
                        rtol=self.rtol, atol=self.atol)
        self.work += int(sol.nfev)
        if not sol.success:
            raise SimulationFailure(f"integrator {self.integrator} failed at t = {t0:.6g} s: {sol.message}",
                                    time=t0, cause=f"integrator failure ({sol.message})")
        return [float(v) for v in sol.y[:, -1]]


class _ZoneRecorder(ChannelRecorder):
    """Channels of an analytic run in a pipe with friction zones: the coefficient under each wheel
    and the coefficient rolling needs (:meth:`AnalyticPlant._friction_need`), computed at the start
    of every interval; the last row's after the run."""

    def __init__(self, plant: AnalyticPlant):
        self._plant = plant
        self._wheels = ("rotor_0", "rotor_1", "rotor_2", "stator_0", "stator_1", "stator_2")   # as MuJoCo's
        self.units = {"friction_need_rotor": "1", "friction_need_stator": "1",
                      **{f"wall_friction_{w}": "1" for w in self._wheels}}
        self._z: list[float] = []
        plant_sample = plant.sample
        append = self._z.append

        def sample():
            out = plant_sample()
            append(out[1])
            return out

        self.sample = sample

    def channels(self, m: int, x: np.ndarray, z_dot: np.ndarray, u: np.ndarray) -> dict[str, np.ndarray]:
        pl = self._plant
        rows = list(pl._need_rows[:m])
        if len(rows) < m:       # the last row (no interval after it) and a failed interval's row
            for k in range(len(rows), m):
                nr, ns, mu = pl._friction_need(pl._t0 + k * pl.control_dt, tuple(x[k]), self._z[k], float(u[k, 0]))
                rows.append((nr, ns, *mu.tolist()))
        a = np.array(rows, dtype=float).reshape(m, 8)
        out = {"friction_need_rotor": a[:, 0], "friction_need_stator": a[:, 1]}
        out.update({f"wall_friction_{w}": a[:, 2 + j] for j, w in enumerate(self._wheels)})
        return out
