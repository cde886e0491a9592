"""Optional native wall update: the tangent planes moved inside MuJoCo's step, in C.

The MuJoCo plant must move its six wall planes before every physics step (see
:mod:`pipesim.plants.mujoco_plant`). From Python that costs about 8 us a step, more than half a
physics step of this model. This module compiles (once, with the system C compiler, against the
headers shipped in the ``mujoco`` wheel) a ``mjcb_control`` callback that does the same
computation inside ``mj_step``, so a control interval runs as one ``mj_step(m, d, n)`` call.

The callback is global to the process (MuJoCo has one ``mjcb_control``); it acts only on models
whose ``mjData.userdata`` starts with :data:`MAGIC` and has the enable flag set, which only
:class:`~pipesim.plants.mujoco_plant.MujocoPlant` writes. Layout of ``userdata`` (``NUSERDATA``
numbers, then the radius profile): ``[MAGIC, rho (the pipe radius of the model), rotor_dof, stator_wz_dof,
enabled, leg_body x6, wheel_body x6, mocap_id x6, call_counter, n, tyre block start (0: none),
z_1..z_n, rho_1..rho_n]``. With
``n >= 2`` each plane sits at the local radius ``rho(z)`` of its wheel's axial position
(piecewise linear, constant beyond the ends) and is tilted by the cone angle ``atan(d rho / dz)``
about the tangential axis ``e_z x n``, as the Python update does (``-n``: not tilted).

Friction zones follow the profile (at ``b = NUSERDATA + 2 |n|``, :func:`zone_block_size`):
``[n_zones, base mu, plane geom x6, mu x6 (written), scrub, then per zone z, length / 2, angle,
width / 2 (>= pi: the whole circumference), mu, edge]``. With ``n_zones > 0`` the callback writes
each plane's ``geom_friction`` (sliding, and torsional ``scrub x mu`` if ``scrub > 0``: a contact
patch's ``(2/3) a``) from the zone under the plane's anchor point (the point
where the leg axis meets the wall, i.e. the wheel's contact) for the next step's collision, as
:func:`pipesim.pipe.zone_friction` computes it, and copies the six values to the ``mu`` slots
(the recorded channels). The model is written through a cast of MuJoCo's ``const mjModel*``:
the plant owns its model, and collision reads ``geom_friction`` afresh at every step.

Tyres (:mod:`pipesim.tyres`, ``tyre_law = "creep"``): with a tyre block (:data:`TYRE_FIELDS`) the
callback also sets, before every step, the bias of each wheel's three tyre actuators (the tread's
Maxwell elements; the C source says how), also when the wall update is not enabled (a bench
model without walls: :mod:`pipesim.multibody.tyre_bench`). MuJoCo calls ``mjcb_control`` after the
velocity stage, so the actuators' velocities and the previous step's contact-sensor forces are
there to read, and before actuation, so the bias it writes acts in this step.

Inside ``mj_forward`` the callback sees the kinematics of the current state; the planes it
writes serve the next step's collision, so each is placed at its leg axis turned about the pipe
axis by ``(rate + timestep * rate_dot) * timestep`` (rotor wheels ``phi_dot + omega_z``, stator
wheels ``omega_z``; the semi-implicit integrator moves positions with the new velocity, and
``qacc`` still holds the last step's acceleration when the callback runs), as the Python
per-step update (``wall_normal="leg"``) places it after ``mj_kinematics``, up to the change of
the acceleration within one step. An ``mj_forward`` outside ``mj_step`` runs the callback too and
so leaves the planes one step ahead of the next step's collision; the plant compares the call
counter with its value after the last step and puts the planes back on the wheels first.

:func:`install` returns False (and the plant falls back to the Python update) if no compiler is
found or compilation fails; set ``PIPESIM_NO_NATIVE=1`` to refuse it. The library is kept in a
private per-user cache (``$PIPESIM_CACHE``, else ``$XDG_CACHE_HOME/pipesim`` or
``~/.cache/pipesim``) and loaded only after its owner, mode and hash are checked
(:mod:`pipesim.multibody.native_cache`).
"""

from __future__ import annotations

import ctypes
import os
import shutil
from pathlib import Path

import mujoco

from pipesim.multibody.native_cache import NativeBuild, load_library

__all__ = ["install", "available", "MAGIC", "NUSERDATA", "OFFSETS", "ZONE_HEADER", "ZONE_ROW", "zone_block_size",
           "TYRE_HEADER", "TYRE_ROW", "TYRE", "tyre_block_size"]

MAGIC = 731415.9265
NUSERDATA = 26
OFFSETS = {"magic": 0, "radius": 1, "rotor_dof": 2, "wz_dof": 3, "enabled": 4, "legs": 5, "wheels": 11,
           "mocap": 17, "counter": 23, "profile_n": 24, "tyres": 25, "profile": 26}
#: Friction-zone block: n_zones, base mu, plane geoms (6), mu written (6), scrub factor; then
#: ZONE_ROW per zone.
ZONE_HEADER = 15
ZONE_ROW = 6


def zone_block_size(n_zones: int) -> int:
    """Numbers of ``userdata`` the friction-zone block takes (0 without zones)."""
    return ZONE_HEADER + ZONE_ROW * n_zones if n_zones else 0


#: Tyre block (its start in ``userdata[OFFSETS["tyres"]]``, 0: none): a header of TYRE_HEADER
#: numbers ``[n_rows, time of the last call]``, then TYRE_ROW numbers per wheel, named by
#: TYRE_FIELDS (configuration first, then the tread state, then what the last call applied).
TYRE_HEADER = 2
TYRE_FIELDS = (
    "act_lat", "act_long", "act_spin", "site", "refsite", "rolling_axis", "normal_adr",
    "c_lat", "c_long", "c_spin", "sigma", "f_ref", "mu", "pivot", "hertz",
    "y_lat", "y_long", "y_spin", "den_force", "den_spin",
    "f_lat", "f_long", "m_spin", "speed", "normal", "sliding",
)
TYRE_ROW = len(TYRE_FIELDS)
TYRE = {name: i for i, name in enumerate(TYRE_FIELDS)}


def tyre_block_size(n_rows: int) -> int:
    """Numbers of ``userdata`` the tyre block takes (0 without tyres)."""
    return TYRE_HEADER + TYRE_ROW * n_rows if n_rows else 0

_SOURCE = r"""
#include <math.h>
#include <mujoco/mujoco.h>
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define MAGIC %(magic)r
#define NUSER %(nuser)d

/* local radius and slope d rho / dz at z of the profile table u[24] = n, z at u + 26, rho at u + 26 + n */
static void local_radius(const mjtNum* u, int nu, mjtNum z, mjtNum R, mjtNum* rho, mjtNum* slope) {
  int n = (int)u[24], tilt = n > 0;   /* a negative n: planes at the local radius, not tilted */
  if (n < 0) n = -n;
  *rho = R; *slope = 0.0;
  if (n < 2 || 26 + 2 * n > nu) return;
  const mjtNum* zs = u + 26; const mjtNum* rs = u + 26 + n;
  if (z < zs[0]) { *rho = rs[0]; return; }
  if (z >= zs[n - 1]) { *rho = rs[n - 1]; return; }
  int i = 0;
  while (i < n - 2 && z >= zs[i + 1]) i++;
  mjtNum sl = (rs[i + 1] - rs[i]) / (zs[i + 1] - zs[i]);
  *rho = rs[i] + sl * (z - zs[i]);
  if (tilt) *slope = sl;
}

/* friction coefficient at axial position z, azimuth a on a wall of radius rho (zone block zb) */
static mjtNum zone_mu(const mjtNum* zb, mjtNum z, mjtNum a, mjtNum rho) {
  int nz = (int)zb[0];
  mjtNum base = zb[1];
  for (int j = 0; j < nz; j++) {
    const mjtNum* r = zb + 15 + 6 * j;
    mjtNum in = r[1] - fabs(z - r[0]);
    if (r[3] < M_PI) {
      mjtNum da = fmod(a - r[2] + M_PI, 2.0 * M_PI);
      if (da < 0) da += 2.0 * M_PI;
      mjtNum ia = (r[3] - fabs(da - M_PI)) * rho;
      if (ia < in) in = ia;
    }
    mjtNum w;
    if (r[5] <= 0) w = in >= 0 ? 1.0 : 0.0;
    else w = in <= 0 ? 0.0 : (in >= r[5] ? 1.0 : in / r[5]);
    if (w >= 1) return r[4];
    if (w > 0) return base + w * (r[4] - base);
  }
  return base;
}

/* Tyres (pipesim.tyres): per wheel a Maxwell element per direction, tread spring k = C / sigma
   relaxing at V / sigma, realised through three affine-bias actuators (site transmission from the
   wheel centre, refsite the wall plane, gear = the contact point's velocity along the direction),
   whose bias force -k (y + h v+) / (1 + h V / sigma) MuJoCo's implicit integrator takes at the end
   velocity v+. The update of y with v+ finishes at the next call (when v+ is known); past
   Coulomb's circle (the moment: the pivoting bound) the force is the bound along the trial. */
static void tyres(const mjModel* m, mjData* d, mjtNum* tb) {
  int n = (int)tb[0];
  mjtNum h = m->opt.timestep;
  int finish = d->time != tb[1];     /* an mj_forward at the same time must not finish twice */
  tb[1] = d->time;
  for (int i = 0; i < n; i++) {
    mjtNum* r = tb + %(th)d + %(tr)d * i;
    int al = (int)r[%(act_lat)d], ao = (int)r[%(act_long)d], as = (int)r[%(act_spin)d];
    mjtNum vl = d->actuator_velocity[al], vo = d->actuator_velocity[ao];
    mjtNum vs = as >= 0 ? d->actuator_velocity[as] : 0.0;
    if (finish) {
      if (r[%(den_force)d] > 0) {
        r[%(y_lat)d] = (r[%(y_lat)d] + h * vl) / r[%(den_force)d];
        r[%(y_long)d] = (r[%(y_long)d] + h * vo) / r[%(den_force)d];
      }
      if (r[%(den_spin)d] > 0) r[%(y_spin)d] = (r[%(y_spin)d] + h * vs) / r[%(den_spin)d];
      /* a relaxing tread decays geometrically: flush it to zero before it turns subnormal (slow) */
      for (int j = %(y_lat)d; j <= %(y_spin)d; j++) if (fabs(r[j]) < 1e-200) r[j] = 0.0;
    }
    r[%(den_force)d] = r[%(den_spin)d] = 0.0;
    mjtNum* bl = m->actuator_biasprm + mjNBIAS * al;
    mjtNum* bo = m->actuator_biasprm + mjNBIAS * ao;
    mjtNum* bs = as >= 0 ? m->actuator_biasprm + mjNBIAS * as : 0;
    /* rolling speed V: the speed of the contact point along the rolling direction (a refsite axis),
       the point at the refsite (the wall plane's origin, on the leg axis) moving with the wheel's
       carrier (its parent body: the leg, not the spinning wheel). For a rotor wheel that is
       R phi_dot, not the wheel centre's b phi_dot. (The library is not linked to MuJoCo:
       mj_objectVelocity by hand, v = v_com + w x (p - c).) */
    int site = (int)r[%(site)d], b = m->body_parentid[m->site_bodyid[site]];
    const mjtNum* cv = d->cvel + 6 * b;
    const mjtNum* c = d->subtree_com + 3 * m->body_rootid[b];
    const mjtNum* p = d->site_xpos + 3 * (int)r[%(refsite)d];
    mjtNum dx = p[0] - c[0], dy = p[1] - c[1], dz = p[2] - c[2];
    mjtNum v0 = cv[3] + cv[1] * dz - cv[2] * dy, v1 = cv[4] + cv[2] * dx - cv[0] * dz;
    mjtNum v2 = cv[5] + cv[0] * dy - cv[1] * dx;
    const mjtNum* F = d->site_xmat + 9 * (int)r[%(refsite)d];
    int ax = (int)r[%(rolling_axis)d];
    mjtNum V = fabs(v0 * F[ax] + v1 * F[3 + ax] + v2 * F[6 + ax]);
    mjtNum fn = d->sensordata[(int)r[%(normal_adr)d]];   /* the last step's normal force */
    r[%(speed)d] = V; r[%(normal)d] = fn;
    if (!(fn > 0)) {   /* off the wall: no force, the tread relaxes */
      bl[0] = bl[2] = bo[0] = bo[2] = 0.0;
      if (bs) bs[0] = bs[2] = 0.0;
      r[%(y_lat)d] = r[%(y_long)d] = r[%(y_spin)d] = 0.0;
      r[%(f_lat)d] = r[%(f_long)d] = r[%(m_spin)d] = 0.0; r[%(sliding)d] = 0.0;
      continue;
    }
    mjtNum s = r[%(hertz)d] > 0 ? cbrt(fn / r[%(f_ref)d]) : 1.0;
    mjtNum sig = r[%(sigma)d] * s;
    mjtNum kl = r[%(c_lat)d] * s * s / sig, ko = r[%(c_long)d] * s * s / sig;
    mjtNum ks = r[%(c_spin)d] * s * s * s * s / sig;
    mjtNum den = 1.0 + h * V / sig;
    mjtNum fl = -kl * (r[%(y_lat)d] + h * vl) / den, fo = -ko * (r[%(y_long)d] + h * vo) / den;
    mjtNum lim = r[%(mu)d] * fn, mag = sqrt(fl * fl + fo * fo);
    int sliding = 0;
    if (mag <= lim) {
      bl[0] = -kl * r[%(y_lat)d] / den; bl[2] = -kl * h / den;
      bo[0] = -ko * r[%(y_long)d] / den; bo[2] = -ko * h / den;
      r[%(den_force)d] = den;
    } else {
      fl *= lim / mag; fo *= lim / mag; sliding = 1;
      bl[0] = fl; bl[2] = 0.0;
      bo[0] = fo; bo[2] = 0.0;
      r[%(y_lat)d] = -fl / kl; r[%(y_long)d] = -fo / ko;
    }
    r[%(f_lat)d] = fl; r[%(f_long)d] = fo;
    if (bs && ks > 0) {
      mjtNum ms = -ks * (r[%(y_spin)d] + h * vs) / den, mlim = r[%(mu)d] * fn * r[%(pivot)d] * s;
      if (fabs(ms) <= mlim) {
        bs[0] = -ks * r[%(y_spin)d] / den; bs[2] = -ks * h / den;
        r[%(den_spin)d] = den;
      } else {
        ms = ms > 0 ? mlim : -mlim; sliding |= 2;
        bs[0] = ms; bs[2] = 0.0;
        r[%(y_spin)d] = -ms / ks;
      }
      r[%(m_spin)d] = ms;
    } else {   /* no spin moment: no spin tread either */
      if (bs) bs[0] = bs[2] = 0.0;
      r[%(m_spin)d] = r[%(y_spin)d] = 0.0;
    }
    r[%(sliding)d] = sliding;
  }
}

void pipesim_wall_callback(const mjModel* m, mjData* d) {
  if (m->nuserdata < NUSER) return;
  mjtNum* u = d->userdata;
  if (u[0] != MAGIC) return;
  int ta = (int)u[25];
  if (ta >= NUSER && ta + 2 <= m->nuserdata && u[ta] > 0
      && ta + %(th)d + %(tr)d * (int)u[ta] <= m->nuserdata) tyres(m, d, u + ta);
  if (u[4] == 0) return;
  mjtNum R = u[1];
  mjtNum dt = m->opt.timestep;
  int rd = (int)u[2], wd = (int)u[3];
  int np_ = (int)u[24]; if (np_ < 0) np_ = -np_;
  /* the zone block follows the profile; a tyre block there instead means no zones */
  mjtNum* zb = (NUSER + 2 * np_ + 15 <= m->nuserdata && u[NUSER + 2 * np_] > 0 && ta != NUSER + 2 * np_)
               ? u + NUSER + 2 * np_ : 0;
  /* semi-implicit Euler advances positions with the NEW velocity, v + dt a; qacc still holds
     the previous step's acceleration here (it is recomputed after the control callback) */
  mjtNum wz = d->qvel[wd] + dt * d->qacc[wd];
  mjtNum th_r = (wz + d->qvel[rd] + dt * d->qacc[rd]) * dt, th_s = wz * dt;
  for (int k = 0; k < 6; k++) {
    int leg = (int)u[5 + k], wheel = (int)u[11 + k], mc = (int)u[17 + k];
    mjtNum th = k < 3 ? th_r : th_s;
    mjtNum c = cos(th), s = sin(th), ch = cos(0.5 * th), sh = sin(0.5 * th);
    const mjtNum* xm = d->xmat + 9 * leg;
    mjtNum nx = xm[2], ny = xm[5], nz = xm[8];
    mjtNum* p = d->mocap_pos + 3 * mc;
    mjtNum zw = d->xpos[3 * wheel + 2], rho, slope;
    local_radius(u, m->nuserdata, zw, R, &rho, &slope);
    mjtNum rx = c * nx - s * ny, ry = s * nx + c * ny;
    p[0] = rho * rx;
    p[1] = rho * ry;
    p[2] = rho * nz + zw;
    const mjtNum* q = d->xquat + 4 * leg;           /* q_z(th) * q_leg * (0, 1, 0, 0) */
    mjtNum w2 = ch * q[0] - sh * q[3], x2 = ch * q[1] - sh * q[2];
    mjtNum y2 = ch * q[2] + sh * q[1], z2 = ch * q[3] + sh * q[0];
    mjtNum* o = d->mocap_quat + 4 * mc;
    o[0] = -x2; o[1] = w2; o[2] = z2; o[3] = -y2;
    if (slope != 0.0) {   /* cone: turn by atan(slope) about a = e_z x n / |n_xy| */
      mjtNum nh = sqrt(rx * rx + ry * ry);
      mjtNum hb = 0.5 * atan(slope), cb = cos(hb), sb = sin(hb) / nh;
      mjtNum ax = -ry * sb, ay = rx * sb;          /* (cb, ax, ay, 0) * o */
      mjtNum w0 = o[0], x0 = o[1], y0 = o[2], z0 = o[3];
      o[0] = cb * w0 - ax * x0 - ay * y0;
      o[1] = cb * x0 + ax * w0 + ay * z0;
      o[2] = cb * y0 + ay * w0 - ax * z0;
      o[3] = cb * z0 + ax * y0 - ay * x0;
    }
    if (zb) {   /* the wall's friction under the anchor point p, for the next step's collision */
      mjtNum mu = zone_mu(zb, p[2], atan2(p[1], p[0]), rho);
      ((mjModel*)m)->geom_friction[3 * (int)zb[2 + k]] = mu;
      if (zb[14] > 0) ((mjModel*)m)->geom_friction[3 * (int)zb[2 + k] + 1] = zb[14] * mu;
      zb[8 + k] = mu;
    }
  }
  u[23] += 1.0;
}
"""

_STATE: dict = {"tried": False, "lib": None, "callback": None, "error": ""}


def _build_description() -> NativeBuild:
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:
        raise RuntimeError("no C compiler found")
    include = Path(mujoco.__file__).parent / "include"
    if not (include / "mujoco" / "mujoco.h").is_file():
        raise RuntimeError(f"MuJoCo headers not found under {include}")
    src = _SOURCE % {"magic": MAGIC, "nuser": NUSERDATA, "th": TYRE_HEADER, "tr": TYRE_ROW, **TYRE}
    return NativeBuild(name="pipewall", source=src, compiler=cc, flags=("-O2", "-shared", "-fPIC", f"-I{include}"),
                       libs=("-lm",), depends_on=(f"mujoco {mujoco.__version__}",))


def _compile() -> ctypes.CDLL:
    """The callback library, from the verified per-user cache (:mod:`pipesim.multibody.native_cache`)."""
    return load_library(_build_description())


def no_native_requested() -> bool:
    """``PIPESIM_NO_NATIVE`` set to anything but empty, ``0``, ``false``, ``no`` or ``off`` (so that
    ``PIPESIM_NO_NATIVE=0`` means what it says)."""
    return os.environ.get("PIPESIM_NO_NATIVE", "").strip().lower() not in ("", "0", "false", "no", "off")


def install() -> bool:
    """Compile (once) and install the callback as ``mjcb_control``; True if it is in place."""
    if not _STATE["tried"]:
        _STATE["tried"] = True
        if no_native_requested():
            _STATE["error"] = "PIPESIM_NO_NATIVE is set"
        else:
            try:
                lib = _compile()
                _STATE["callback"] = lib.pipesim_wall_callback
                _STATE["lib"] = lib
            except Exception as exc:  # no compiler, no headers, no symbol, ...: fall back to Python
                _STATE["error"] = str(exc)
    if _STATE["lib"] is None:
        return False
    mujoco.set_mjcb_control(_STATE["callback"])
    return True


def available() -> tuple[bool, str]:
    """``(installed, reason if not)``."""
    ok = install()
    return ok, _STATE["error"]
