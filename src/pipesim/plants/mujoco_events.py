"""Events of a MuJoCo run in a pipe world, found after the loop from the recorded channels.

Each event is a dict with ``kind``, ``t`` [s] (the first recorded instant of it) and ``wheel``
(``rotor_0`` .. ``stator_2``, or None for the robot as a whole), plus:

=================  ==========================================================================
``deposit_contact``  a wheel touches a deposit: ``deposit`` (its index in the pipe file),
                     ``peak_force`` [N] (largest normal force on it during the contact),
                     ``t_end`` [s] (last instant in contact)
``bead_contact``     the same for a weld bead: ``bead``, ``peak_force``, ``t_end``
``climb``            a wheel went over a deposit: during the contact its centre passed the
                     deposit's centre line along the path (``deposit``, ``t`` when it passed)
``leg_travel``       a leg's slide reached its limit ``+-leg_travel`` (within
                     :data:`TRAVEL_TOLERANCE`): ``compression`` [m], ``t_end``
``stuck``            ``|z_dot|`` below ``stuck_speed`` for ``stuck_time`` while ``|T_m|`` is at
                     its limit (within 1 %): ``t`` its start, ``t_end``, ``torque_limit``; the
                     limit is the smaller of the plant's actuator limit and the run's
                     ``torque_limits`` (none set: no ``stuck``)
=================  ==========================================================================

``climb`` needs the wheel centre on the deposit: the centre's footprint coordinate (axial and
angular offsets in units of the deposit's half extents) falls below 1 during the contact.

:data:`ONLINE_KINDS` can also stop a run where they first happen
(:class:`~pipesim.plants.mujoco_plant.MujocoPlant` ``stop_on``).
"""

from __future__ import annotations

import numpy as np

from pipesim.plants.mujoco_channels import WHEELS

__all__ = ["detect_events", "EVENT_KINDS", "ONLINE_KINDS", "TRAVEL_TOLERANCE", "STUCK_SPEED", "STUCK_TIME"]

EVENT_KINDS = ("deposit_contact", "bead_contact", "climb", "leg_travel", "stuck")
#: Kinds a run can stop on (checked after every control interval).
ONLINE_KINDS = ("deposit_contact", "bead_contact", "leg_travel", "stuck")
#: A slide within this of its limit [m] has reached it (the limit is a soft constraint: MuJoCo
#: lets it overshoot by a fraction of a millimetre under load).
TRAVEL_TOLERANCE = 1e-4
STUCK_SPEED = 1e-3     # [m/s]
STUCK_TIME = 0.5       # [s]


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """``(first, last)`` index pairs of the runs of True in ``mask``."""
    if not mask.any():
        return []
    m = np.concatenate([[False], mask, [False]]).astype(np.int8)
    d = np.diff(m)
    starts, ends = np.nonzero(d == 1)[0], np.nonzero(d == -1)[0] - 1
    return list(zip(starts.tolist(), ends.tolist()))


def detect_events(pipe, params, t: np.ndarray, channels, *, slide_spring, motor_limit: float | None = None,
                  stuck_speed: float = STUCK_SPEED, stuck_time: float = STUCK_TIME) -> list[dict]:
    """Events of :mod:`this module <pipesim.plants.mujoco_events>` from a run's ``channels``
    (the MuJoCo plant's, shape (m,) each) at times ``t`` (m,), sorted by time.

    ``slide_spring`` (6,) [m]: each leg slide's spring reference (slide = it - compression);
    ``motor_limit`` [N m]: the rotor motor's limit (None: no ``stuck`` events)."""
    out: list[dict] = []
    t = np.asarray(t, dtype=float)
    if pipe.deposits or pipe.weld_beads:
        for w in WHEELS:
            f = np.asarray(channels[f"obstacle_force_{w}"])
            for kind, key, items in (("deposit_contact", "deposit", pipe.deposits), ("bead_contact", "bead",
                                                                                       pipe.weld_beads)):
                idx = np.asarray(channels[f"{key}_{w}"])
                for j in range(len(items)):
                    for a, b in _runs((f > 0) & (idx == j)):
                        out.append({"kind": kind, "t": float(t[a]), "wheel": w, key: j,
                                    "peak_force": float(f[a:b + 1].max()), "t_end": float(t[b])})
                        if kind == "deposit_contact":
                            climb = _climb(items[j], channels, w, a, b)
                            if climb is not None:
                                out.append({"kind": "climb", "t": float(t[climb]), "wheel": w, "deposit": j})
    for j, w in enumerate(WHEELS):
        comp = np.asarray(channels[f"leg_compression_{w}"])
        q = slide_spring[j] - comp
        for a, b in _runs(np.abs(q) >= params.leg_travel - TRAVEL_TOLERANCE):
            out.append({"kind": "leg_travel", "t": float(t[a]), "wheel": w, "compression": float(comp[a:b + 1].max()),
                        "t_end": float(t[b])})
    if motor_limit is not None and len(t) > 1:
        zd = np.asarray(channels["z_dot"])
        tm = np.asarray(channels["motor_torque"])
        mask = (np.abs(zd) < stuck_speed) & (np.abs(tm) >= 0.99 * motor_limit)
        for a, b in _runs(mask):
            if t[b] - t[a] >= stuck_time - 1e-12:
                out.append({"kind": "stuck", "t": float(t[a]), "wheel": None, "t_end": float(t[b]),
                            "torque_limit": float(motor_limit)})
    out.sort(key=lambda e: (e["t"], e["kind"]))
    return out


def _climb(dep, channels, w: str, a: int, b: int) -> int | None:
    """Index at which wheel ``w``'s centre is on deposit ``dep`` (footprint coordinate < 1) during
    the contact rows ``a..b``, or None."""
    ang = np.asarray(channels[f"wheel_angle_{w}"][a:b + 1])
    z = np.asarray(channels[f"wheel_z_{w}"][a:b + 1])
    da = np.remainder(ang - dep.angle + np.pi, 2 * np.pi) - np.pi
    u = np.hypot((z - dep.z) / (0.5 * dep.length), da / (0.5 * dep.width))
    on = np.nonzero(u < 1.0)[0]
    return None if on.size == 0 else a + int(on[0])
