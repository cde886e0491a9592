"""Build the MuJoCo model of the robot in its pipe from a :class:`~pipesim.params.RobotParams`.

The MJCF files in ``models/pipesim_robot/`` hold the structure (bodies, joints, actuators,
sensors, equality constraints, collision bits); every number that derives from the parameter
set is written here with :class:`mujoco.MjSpec`, so the TOML parameter file stays the one source
of truth for the analytic and the MuJoCo plant alike.

Geometry. The pipe axis is the world z axis in every scene; the scenes differ in the direction
of gravity, ``-g (cos(theta) x + sin(theta) z)`` for an inclination ``theta`` above the
horizontal. Wheel k of a ring sits at azimuth ``psi_k = 2 pi k / 3``; its leg frame has x along
the pipe axis, z radial outward (the leg and steering axis). With the steering hinge about +z of
the leg frame and the wheel axle along the leg frame's x at ``alpha = 0``, rolling without slip
gives ``z_dot = +R tan(alpha) phi_dot`` (Eq. 1) and a wheel spin rate about the axle
``-(R / r) phi_dot / cos(alpha)`` (Eq. 2), the conventions of :mod:`pipesim.dynamics.corrected`.

Examples
--------
>>> from pipesim.params import load_params
>>> m = build_model(load_params("table1"), pipe="vertical")
>>> m.nq, m.nv
(24, 23)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from pipesim.errors import ConfigError, ParameterError
from pipesim.extras import installed, require
from pipesim.params import RobotParams
from pipesim.pipe import Pipe

__all__ = [
    "ContactSettings", "ModelIndex", "models_root", "scene_path", "check_params", "build_spec", "build_model",
    "rolling_qvel", "wall_poses", "model_pipe_radius", "leg_slide_offset", "DEFAULT_TIMESTEP",
    "MUJOCO_PIPE_SCOPE", "model_radius_profile", "BEAD_SEGMENTS", "WHEEL_BITS",
]

#: Default physics timestep [s]; see :mod:`pipesim.plants.mujoco_plant` for the reasons.
DEFAULT_TIMESTEP = 5e-4

_N = 3  # wheels per ring: the MJCF files have three legs per ring
# Chosen values that are not in the parameter set (stated here, reported by describe()):
_STATOR_HULL_RADIUS_FRACTION = 0.5   # stator hull = solid cylinder of radius b/2 ...
_STATOR_HULL_LENGTH = 0.10           # ... and length 0.1 m, for its transverse/polar inertia
_ROTOR_TRANSVERSE_FRACTION = 0.6     # rotor transverse inertia = 0.6 I_B (I_B is polar; disc-like)
_STATOR_WHEEL_DIAMETRAL_FRACTION = 0.5  # stator wheel diametral inertia = 0.5 x spin (thin disc)
_PIPE_LENGTH = (-0.6, 2.6)           # extent of the visual pipe along z [m]


@dataclass(frozen=True)
class ContactSettings:
    """Wheel-wall contact and constraint settings.

    Parameters
    ----------
    timeconst : float
        Contact ``solref[0]`` [s]; MuJoCo needs it >= 2 x timestep (checked by the builder).
    dampratio : float
        Contact ``solref[1]`` (1 = critical).
    impratio : float
        Ratio of frictional to normal constraint impedance (elliptic cones only).
    noslip_iterations : int
        Iterations of MuJoCo's post-solver that removes frictional creep (0 = off).
    equality_timeconst : float
        ``solref[0]`` of the differential's joint equalities [s] (>= 2 x timestep).
    equality_solimp : tuple
        ``solimp`` of the joint equalities. With MuJoCo's default (0.9, 0.95) the wheels
        steered 9.4e-3 rad beyond the input on Table 3 at phi_dot = 20 rad/s (the gyroscopic
        torque on the wheels, 1.8e-3 N m each, strains the soft constraint), which made
        ``z_dot`` 2 % faster than ``R tan(alpha) phi_dot``; (0.9999, 0.99999) leaves 2e-5 rad.
    friction_timeconst, friction_solimp
        ``solreffriction``/``solimpfriction`` of the rotor hinge's dry friction (Eq. 13). MuJoCo's
        default (0.02 s, 0.9-0.95) lets the rotor creep at 0.72 rad/s under half the friction
        torque (Table 1, alpha = 0.6); 0.001 s with 0.99-0.999 creeps at 0.004 rad/s, the order
        of the corrected model's ``tanh(phi_dot / 0.01)`` regularisation (0.0055 rad/s).
    solimp : tuple
        Contact ``solimp`` (MuJoCo's default).
    """

    timeconst: float = 0.001
    dampratio: float = 1.0
    impratio: float = 100.0
    noslip_iterations: int = 0
    equality_timeconst: float = 0.001
    solimp: tuple = (0.9, 0.95, 0.001, 0.5, 2.0)
    equality_solimp: tuple = (0.9999, 0.99999, 0.001, 0.5, 2.0)
    friction_timeconst: float = 0.001
    friction_solimp: tuple = (0.99, 0.999, 0.001, 0.5, 2.0)


@dataclass(frozen=True)
class ModelIndex:
    """Addresses into ``qpos``/``qvel``/``sensordata``/bodies of a compiled pipesim model.

    Arrays are ``(3,)`` integer arrays ordered by wheel index k; ``*_qpos``/``*_dof`` are joint
    addresses in ``qpos``/``qvel``.
    """

    stator_body: int
    stator_qpos: int          # freejoint: qpos[a:a+3] position, [a+3:a+7] quaternion
    stator_dof: int           # freejoint: qvel[a:a+3] linear, [a+3:a+6] angular velocity
    rotor_jnt: int
    rotor_qpos: int
    rotor_dof: int
    input_qpos: int
    input_dof: int
    steer_qpos: np.ndarray
    steer_dof: np.ndarray
    rotor_slide_qpos: np.ndarray
    rotor_slide_dof: np.ndarray
    stator_slide_qpos: np.ndarray
    stator_slide_dof: np.ndarray
    rotor_spin_qpos: np.ndarray
    rotor_spin_dof: np.ndarray
    stator_spin_qpos: np.ndarray
    stator_spin_dof: np.ndarray
    wheel_bodies: np.ndarray  # (6,): rotor wheels 0..2 then stator wheels 0..2
    mocap_ids: np.ndarray     # (6,): mocap index of each wheel's wall plane, same order
    sensor_phi: int
    sensor_phi_dot: int
    sensor_alpha: int
    sensor_alpha_dot: int
    sensor_pos: int           # framepos of stator_origin: z at +2
    sensor_linvel: int        # framelinvel of stator_origin: z at +2
    sensor_steer: np.ndarray  # (3,) jointpos of the three steering joints
    sensor_contact: np.ndarray  # (6,) start of each wheel's contact block (found, force(3), linvel(3))

    @classmethod
    def from_model(cls, m: mujoco.MjModel) -> "ModelIndex":
        def jq(name):
            return int(m.joint(name).qposadr[0])

        def jd(name):
            return int(m.joint(name).dofadr[0])

        def sa(name):
            return int(m.sensor(name).adr[0])

        ks = range(_N)
        wheels = [f"rotor_wheel_{k}" for k in ks] + [f"stator_wheel_{k}" for k in ks]
        walls = [f"wall_rotor_{k}" for k in ks] + [f"wall_stator_{k}" for k in ks]
        return cls(
            stator_body=int(m.body("stator").id),
            stator_qpos=jq("stator_free"), stator_dof=jd("stator_free"),
            rotor_jnt=int(m.joint("rotor_hinge").id),
            rotor_qpos=jq("rotor_hinge"), rotor_dof=jd("rotor_hinge"),
            input_qpos=jq("steer_input_hinge"), input_dof=jd("steer_input_hinge"),
            steer_qpos=np.array([jq(f"rotor_leg_{k}_steer") for k in ks]),
            steer_dof=np.array([jd(f"rotor_leg_{k}_steer") for k in ks]),
            rotor_slide_qpos=np.array([jq(f"rotor_leg_{k}_slide") for k in ks]),
            rotor_slide_dof=np.array([jd(f"rotor_leg_{k}_slide") for k in ks]),
            stator_slide_qpos=np.array([jq(f"stator_leg_{k}_slide") for k in ks]),
            stator_slide_dof=np.array([jd(f"stator_leg_{k}_slide") for k in ks]),
            rotor_spin_qpos=np.array([jq(f"rotor_wheel_{k}_spin") for k in ks]),
            rotor_spin_dof=np.array([jd(f"rotor_wheel_{k}_spin") for k in ks]),
            stator_spin_qpos=np.array([jq(f"stator_wheel_{k}_spin") for k in ks]),
            stator_spin_dof=np.array([jd(f"stator_wheel_{k}_spin") for k in ks]),
            wheel_bodies=np.array([m.body(w).id for w in wheels]),
            mocap_ids=np.array([m.body_mocapid[m.body(w).id] for w in walls]),
            sensor_phi=sa("phi"), sensor_phi_dot=sa("phi_dot"),
            sensor_alpha=sa("alpha"), sensor_alpha_dot=sa("alpha_dot"),
            sensor_pos=sa("stator_origin_pos"), sensor_linvel=sa("stator_origin_linvel"),
            sensor_steer=np.array([sa(f"rotor_leg_{k}_steer_pos") for k in ks]),
            sensor_contact=np.array([sa(f"{w}_contact") for w in wheels]),
        )


def models_root() -> Path:
    """Folder holding ``pipesim_robot/``: the wheel's ``pipesim/_models`` or the repository's ``models/``."""
    packaged = resources.files("pipesim") / "_models"
    if packaged.is_dir():
        return Path(str(packaged))
    repo = Path(__file__).resolve().parents[3] / "models"
    if not (repo / "pipesim_robot").is_dir():
        raise ConfigError(f"cannot find the MJCF models: neither {packaged} nor {repo}/pipesim_robot exists")
    return repo


def scene_path(pipe: Pipe | str | float) -> Path:
    """Scene file for ``pipe``: ``scene_vertical.xml``, ``scene_horizontal.xml`` or ``scene_inclined.xml``."""
    name = Pipe.parse(pipe).name
    name = name if name in ("vertical", "horizontal") else "inclined"
    return models_root() / "pipesim_robot" / f"scene_{name}.xml"


def _azimuths() -> np.ndarray:
    return 2.0 * np.pi * np.arange(_N) / _N


def wall_poses(centres: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Tangent wall planes under wheel centres, vectorised.

    Parameters
    ----------
    centres : (n, 3) array
        Wheel centres in world coordinates [m] (the pipe axis is world z).
    radius : float
        Pipe radius ``R`` [m].

    Returns
    -------
    pos : (n, 3) array
        Point of the pipe wall at the wheel's azimuth and axial position [m].
    quat : (n, 4) array
        Plane orientation ``(w, x, y, z)``: local z (the plane normal) points to the axis,
        ``-e_r``; local x is the pipe axis. It is ``q_z(psi) * q_y(-pi/2)``.
    """
    psi = np.arctan2(centres[:, 1], centres[:, 0])
    c, s = np.cos(psi), np.sin(psi)
    pos = np.stack([radius * c, radius * s, centres[:, 2]], axis=1)
    ch, sh = np.cos(0.5 * psi), np.sin(0.5 * psi)
    a = math.sqrt(0.5)
    quat = a * np.stack([ch, sh, -ch, sh], axis=1)
    return pos, quat


def _pipe_mesh(radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Cut-away pipe shell: trimesh annulus (inner radius ``R`` + 1 mm, 4 mm wall), half of it kept.

    The half facing the overview cameras (face centroids within 90 degrees of azimuth -pi/4) is
    removed so the robot can be seen. Returns ``(vertices (n, 3) [m], faces (f, 3))``.
    """
    trimesh = require("trimesh", "the visual pipe shell (visual_pipe=True)")
    z0, z1 = _PIPE_LENGTH
    mesh = trimesh.creation.annulus(r_min=radius + 0.001, r_max=radius + 0.005, height=z1 - z0, sections=96)
    mesh.apply_translation([0.0, 0.0, 0.5 * (z0 + z1)])
    c = mesh.triangles_center
    az = np.arctan2(c[:, 1], c[:, 0])
    keep = np.cos(az + np.pi / 4) < 0.0   # drop the half centred on azimuth -pi/4 (the cameras)
    mesh.update_faces(keep)
    mesh.remove_unreferenced_vertices()
    return np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int32)


#: Colour of a friction zone on the visual pipe (a wet patch: blue).
ZONE_RGBA = (0.2, 0.45, 0.9, 0.55)


def _zone_mesh(zone, radius: float) -> tuple[np.ndarray, np.ndarray] | None:
    """A friction zone drawn on the cut-away pipe: a thin shell (0.5-1 mm outside the wall of
    radius ``radius``) over the zone's axial and angular extent, in the half the cameras see;
    None if none of it lies there. Returns ``(vertices, faces)`` like :func:`_pipe_mesh`."""
    trimesh = require("trimesh", "the visual pipe shell (visual_pipe=True)")
    mesh = trimesh.creation.annulus(r_min=radius + 0.0005, r_max=radius + 0.001, height=zone.length, sections=192)
    mesh.apply_translation([0.0, 0.0, zone.z])
    c = mesh.triangles_center
    az = np.arctan2(c[:, 1], c[:, 0])
    keep = np.cos(az + np.pi / 4) < 0.0
    if not zone.full_circle:
        keep &= np.abs(np.remainder(az - zone.angle + np.pi, 2 * np.pi) - np.pi) <= 0.5 * zone.width
    if not keep.any():
        return None
    mesh.update_faces(keep)
    mesh.remove_unreferenced_vertices()
    return np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int32)


def _set_body(spec: mujoco.MjSpec, name: str, mass: float, inertia, pos=None) -> None:
    b = spec.body(name)
    b.explicitinertial = True
    b.mass = float(mass)
    b.ipos = [0.0, 0.0, 0.0]
    b.iquat = [1.0, 0.0, 0.0, 0.0]
    b.inertia = [float(v) for v in inertia]
    b.fullinertia = [np.nan] * 6
    if pos is not None:
        b.pos = [float(v) for v in pos]


#: What the MuJoCo scenes can represent (other pipe features are refused).
MUJOCO_PIPE_SCOPE = "a straight pipe with a radius profile, deposits, weld beads and friction zones"
#: Obstacle contact sensor: data ``found force pos`` (bits of mjtConDataField), reduce ``maxforce``.
OBSTACLE_SENSOR_DATA = (1 << int(mujoco.mjtConDataField.mjCONDATA_FOUND)) | (
    1 << int(mujoco.mjtConDataField.mjCONDATA_FORCE)) | (1 << int(mujoco.mjtConDataField.mjCONDATA_POS))
OBSTACLE_SENSOR_REDUCE = 2
OBSTACLE_BLOCK = 7   # found (1), force (3, normal first), pos (3, world)
#: Capsules per weld-bead ring: the chords' midpoints sit ``Ra (1 - cos(pi / n))`` (0.06 mm at
#: Ra = 0.11 m) nearer the axis than their ends, the ripple a wheel rolling along a bead feels.
BEAD_SEGMENTS = 96
#: Collision bits of the wheels (contype of rotor wheels 0..2, stator wheels 0..2 in robot.xml):
#: the obstacles' conaffinity, so every wheel and nothing else collides with them.
WHEEL_BITS = 2 | 4 | 8 | 16 | 32 | 64
OBSTACLE_RGBA = (0.55, 0.35, 0.15, 1.0)


def _deposit_geom(dep, rho: float) -> dict:
    """MuJoCo geom (type, size, pos, quat) of a wall deposit on a wall of radius ``rho`` [m].

    Frame: x radial outward at the deposit's angle, y tangential, z the pipe axis. ``ellipsoid``:
    semi-axes (height, rho width / 2, length / 2) centred on the wall, so half of it protrudes.
    ``cap``: a spherical cap of height ``h`` over a base of axial radius ``a = length / 2`` is the
    part of a sphere of radius ``(a^2 + h^2) / (2 h)`` beyond the wall; scaled tangentially to the
    angular width, an ellipsoid sunk into the wall. ``box``: inner face ``height`` from the wall,
    as deep again behind it (the wall curves away under its tangential edges).
    """
    a = 0.5 * dep.length
    half_arc = 0.5 * rho * dep.width
    h = dep.height
    if dep.shape == "ellipsoid":
        gtype, size, rc = mujoco.mjtGeom.mjGEOM_ELLIPSOID, (h, half_arc, a), rho
    elif dep.shape == "cap":
        rs = (a * a + h * h) / (2.0 * h)
        gtype, size, rc = mujoco.mjtGeom.mjGEOM_ELLIPSOID, (rs, rs * half_arc / a, rs), rho - h + rs
    else:
        gtype, size, rc = mujoco.mjtGeom.mjGEOM_BOX, (h, rho * math.sin(0.5 * dep.width), a), rho
    c, sn = math.cos(dep.angle), math.sin(dep.angle)
    return {"type": gtype, "size": [float(v) for v in size], "pos": [rc * c, rc * sn, dep.z],
            "quat": [math.cos(0.5 * dep.angle), 0.0, 0.0, math.sin(0.5 * dep.angle)]}


def _add_obstacles(spec: mujoco.MjSpec, pipe: Pipe, params: RobotParams, contact: "ContactSettings") -> None:
    """Deposits (geoms ``deposit_<i>``) and weld beads (rings of capsules ``bead_<i>_<j>``) on the
    static body ``pipe_obstacles``: collision with the six wheels only (contype 0, conaffinity the
    wheels' bits; the wall planes have contype 0 too), wall friction and contact softness."""
    body = spec.worldbody.add_body(name="pipe_obstacles")
    common = dict(contype=0, conaffinity=WHEEL_BITS, condim=3, group=1, rgba=list(OBSTACLE_RGBA),
                  friction=[params.wall_friction, 0.0, 0.0], solref=[contact.timeconst, contact.dampratio],
                  solimp=list(contact.solimp), density=0.0)
    for i, dep in enumerate(pipe.deposits):
        g = _deposit_geom(dep, pipe.radius_at(params, dep.z))
        body.add_geom(name=f"deposit_{i}", **g, **common)
    for i, bead in enumerate(pipe.weld_beads):
        rho = pipe.radius_at(params, bead.z)
        h, a = bead.height, 0.5 * bead.width
        c = (a * a + h * h) / (2.0 * h)          # capsule radius: protrudes h over an axial width w
        ra = rho - h + c
        th = 2.0 * math.pi * np.arange(BEAD_SEGMENTS + 1) / BEAD_SEGMENTS
        for j in range(BEAD_SEGMENTS):
            p0 = [ra * math.cos(th[j]), ra * math.sin(th[j]), bead.z]
            p1 = [ra * math.cos(th[j + 1]), ra * math.sin(th[j + 1]), bead.z]
            body.add_geom(name=f"bead_{i}_{j}", type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=p0 + p1,
                          size=[c, 0.0, 0.0], **common)



def check_params(params: RobotParams) -> None:
    """Refuse (:class:`ParameterError`) a parameter set the MuJoCo model cannot be built from, as far as
    that is known without building it: other than three wheels per ring, no leg travel."""
    if params.n_wheels != _N:
        raise ParameterError(f"the MuJoCo model has {_N} wheels per ring, got n_wheels = {params.n_wheels}")
    if not params.leg_travel > 0:
        raise ParameterError(f"parameter leg_travel must be > 0 on the MuJoCo plant (each leg slides within "
                             f"+-leg_travel), got {params.leg_travel!r}{params._where()}")


def build_spec(
    params: RobotParams,
    *,
    pipe: Pipe | str | float = "vertical",
    gravity: bool = True,
    timestep: float = DEFAULT_TIMESTEP,
    contact: ContactSettings | None = None,
    actuator_limits: tuple[float, float] | None = None,
    visual_pipe: bool | None = None,
) -> mujoco.MjSpec:
    """The scene for ``pipe`` with every parameter-derived value written from ``params``.

    Parameters
    ----------
    params : RobotParams
        Parameter set (must have ``n_wheels == 3``: the MJCF has three legs per ring).
    pipe : Pipe or any spelling of :meth:`pipesim.pipe.Pipe.parse`
        The pipe: its inclination sets gravity, its radius ``rho`` the wall planes and the visual
        pipe. The robot is built at its nominal leg length; in a pipe of ``rho != R = b + r`` the
        keyframe puts every leg slide at ``rho - R``, where its spring (preloaded to ``F_N`` at
        the nominal length) pushes with ``F_N + k (R - rho)``. The radius is stored in the model
        as the custom numeric ``pipe_radius`` (read by the plant and its wall updates).
    gravity : bool
        False switches gravity off.
    timestep : float
        Physics timestep [s].
    contact : ContactSettings, optional
        Contact and equality softness; default :class:`ContactSettings()`.
    actuator_limits : (T_m_max, T_s_max), optional
        Symmetric force and control limits of the two motors [N m]; default the parameters'
        ``n T_stall`` (:attr:`~pipesim.params.RobotParams.torque_limits`) where they have one,
        else none. Given here, they replace the parameters' (the torque-speed line, a function
        of the state, is applied by the runner: :mod:`pipesim.dynamics.actuators`).
    visual_pipe : bool or None
        Add the trimesh cut-away pipe (visual only: group 1, no contact, no mass; the physics is
        the same without it). None (default): add it if trimesh (the ``video`` extra) is
        installed; True: require it.
    """
    check_params(params)
    contact = contact or ContactSettings()
    if not timestep > 0:
        raise ConfigError(f"timestep must be > 0 s, got {timestep}")
    for key in ("timeconst", "equality_timeconst", "friction_timeconst"):
        tc = getattr(contact, key)
        if tc < 2 * timestep - 1e-15:
            raise ConfigError(
                f"contact {key} = {tc} s must be at least 2 x timestep = {2 * timestep} s (MuJoCo's stability rule)"
            )
    pipe = Pipe.parse(pipe)
    pipe.refuse_features("the MuJoCo plant", MUJOCO_PIPE_SCOPE,
                         allowed=("radius_profile", "deposits", "weld_beads", "friction_zones"))
    pipe.seated_params(params)   # refuses a radius the legs cannot reach, with the numbers
    pipe.check_for(params)       # ... and a profile, deposit or bead they cannot absorb
    incl = pipe.inclination
    rho_rotor = pipe.radius_at(params, params.ring_spacing)   # local radius at each ring's start
    rho_stator = pipe.radius_at(params, 0.0)
    rho = rho_rotor
    spec = mujoco.MjSpec.from_file(str(scene_path(pipe)))
    p = params
    R, r, rs = p.pipe_radius, p.wheel_radius, p.stator_wheel_radius
    bs = R - rs  # stator leg length (stator wheels touch the same wall)
    if bs <= 0:
        raise ParameterError(f"stator_wheel_radius {rs} must be smaller than the pipe radius {R}")

    # ---- options ------------------------------------------------------------------------
    g = p.gravity if gravity else 0.0
    spec.option.timestep = float(timestep)
    spec.option.gravity = [-g * math.cos(incl), 0.0, -g * math.sin(incl)]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = float(contact.impratio)
    spec.option.noslip_iterations = int(contact.noslip_iterations)
    from pipesim.multibody.native_walls import NUSERDATA, tyre_block_size, zone_block_size
    prof_z, prof_r = pipe.radius_profile_table(params)
    # configuration of the optional native wall callback, the radius profile (z..., rho...), then
    # the friction zones, then the tyres
    tyred = params.tyre_law == "creep"
    spec.nuserdata = (NUSERDATA + 2 * len(prof_z) + zone_block_size(len(pipe.friction_zones))
                      + tyre_block_size(2 * _N if tyred else 0))

    # ---- bodies: masses and inertias (see pipesim.dynamics.corrected) ------------------------
    rh = _STATOR_HULL_RADIUS_FRACTION * p.leg_length
    ms = p.stator_mass
    i_ax = 0.5 * ms * rh**2
    i_tr = ms * (3 * rh**2 + _STATOR_HULL_LENGTH**2) / 12.0
    _set_body(spec, "stator", ms, (i_tr, i_tr, i_ax))
    _set_body(spec, "rotor", p.rotor_mass,
              (_ROTOR_TRANSVERSE_FRACTION * p.rotor_polar_inertia,) * 2 + (p.rotor_polar_inertia,),
              pos=(0.0, 0.0, p.ring_spacing))
    _set_body(spec, "steer_input", p.steer_input_mass, (p.steer_input_inertia,) * 3)
    jl = p.leg_axial_inertia
    # wheel-wall friction: sliding, and with a contact patch the torsional (scrub) coefficient
    # (2/3) mu a [m] (condim 4: MuJoCo's torque about the contact normal, bounded by friction[1]
    # times the normal force inside the elliptic cone); the point contact keeps condim 3
    friction = [p.wall_friction, p.scrub_friction, 0.0]
    condim = 4 if p.contact_patch_radius > 0 else 3
    isw = p.stator_wheel_spin_inertia
    isw_d = _STATOR_WHEEL_DIAMETRAL_FRACTION * isw
    for k, psi in enumerate(_azimuths()):
        e_r = (math.cos(psi), math.sin(psi), 0.0)
        _set_body(spec, f"rotor_leg_{k}", p.leg_mass, (jl, jl, jl), pos=[p.leg_length * e for e in e_r])
        # wheel frame = leg frame at alpha = 0: x = axle, y and z diametral
        _set_body(spec, f"rotor_wheel_{k}", p.wheel_mass,
                  (p.wheel_spin_inertia, p.wheel_diametral_inertia, p.wheel_diametral_inertia))
        _set_body(spec, f"stator_leg_{k}", p.stator_leg_mass, (jl, jl, jl), pos=[bs * e for e in e_r])
        # stator wheel: axle along the leg frame's y
        _set_body(spec, f"stator_wheel_{k}", p.stator_wheel_mass, (isw_d, isw, isw_d))

        # ---- legs: spring preload F_N at the contact position (slide q = 0) ------------------
        for kind in ("rotor", "stator"):
            j = spec.joint(f"{kind}_leg_{k}_slide")
            j.stiffness = [float(p.spring_stiffness), 0.0, 0.0]
            j.springref = float(p.normal_force / p.spring_stiffness)
            j.damping = [2.0 * 0.5 * math.sqrt(p.spring_stiffness * (p.wheel_mass + p.leg_mass)), 0.0, 0.0]  # chosen: zeta 0.5
            # leg travel: compression (slide < 0) and extension both bounded by leg_travel
            j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            j.range = [-float(p.leg_travel), float(p.leg_travel)]
        # ---- geoms -------------------------------------------------------------------------
        for kind, rad in (("rotor", r), ("stator", rs)):
            gm = spec.geom(f"{kind}_wheel_{k}_collision")
            gm.size = [rad, 0.0, 0.0]
            gm.friction = friction
            gm.solref = [contact.timeconst, contact.dampratio]
            gm.solimp = list(contact.solimp)
            vis = spec.geom(f"{kind}_wheel_{k}_visual")
            vis.size = [rad, vis.size[1], 0.0]
            wall = spec.geom(f"wall_{kind}_{k}_plane")
            wall.friction = friction
            # the plane's contact parameters win over the wheel's (same values but the friction,
            # which a friction zone sets on the plane at every step: MuJoCo would take the larger)
            wall.priority = 1
            if condim != 3:
                gm.condim = wall.condim = condim
            wall.solref = [contact.timeconst, contact.dampratio]
            wall.solimp = list(contact.solimp)
            if tyred:   # the tyre's forces replace MuJoCo's friction: normal-only contacts
                gm.condim = wall.condim = 1
                _add_tyre(spec, f"{kind}_wheel_{k}", f"wall_{kind}_{k}", rad, axle_along_x=kind == "rotor")
        rod = spec.geom(f"rotor_leg_{k}_rod")
        rod.fromto = [0.0, 0.0, -0.6 * p.leg_length, 0.0, 0.0, 0.0]
        rod = spec.geom(f"stator_leg_{k}_rod")
        rod.fromto = [0.0, 0.0, -0.5 * bs, 0.0, 0.0, 0.0]
        eq = spec.equality(f"steer_{k}_follow")
        eq.solref = [contact.equality_timeconst, 1.0]
        eq.solimp = list(contact.equality_solimp)

    # ---- joints: damping (K_f on the rotor, c_s on the steering input) ---------------------
    spec.joint("rotor_hinge").damping = [float(p.rotor_damping), 0.0, 0.0]
    spec.joint("steer_input_hinge").damping = [float(p.steer_damping), 0.0, 0.0]
    # the motors' rotor inertias reflected through their gears, n^2 J_m (0 without motors)
    spec.joint("rotor_hinge").armature = float(p.rotor_armature)
    spec.joint("steer_input_hinge").armature = float(p.steer_armature)
    spec.joint("rotor_hinge").frictionloss = 0.0   # Eq. 13: set each control interval by the plant
    spec.joint("rotor_hinge").solref_friction = [contact.friction_timeconst, 1.0]
    spec.joint("rotor_hinge").solimp_friction = list(contact.friction_solimp)

    # ---- actuators --------------------------------------------------------------------------
    if actuator_limits is None:
        actuator_limits = tuple(v if math.isfinite(v) else None for v in p.torque_limits)
    for name, lim in zip(("rotor_motor", "steer_motor"), actuator_limits):
        act = spec.actuator(name)
        if lim is None:
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE
        else:
            if not lim > 0:
                raise ConfigError(f"actuator limit of {name} must be > 0 N m, got {lim}")
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.ctrlrange = [-float(lim), float(lim)]
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = [-float(lim), float(lim)]

    # ---- pipe: walls (keyframe) and visual mesh ----------------------------------------------
    psi = np.concatenate([_azimuths(), _azimuths()])
    zc = np.concatenate([np.full(_N, p.ring_spacing), np.zeros(_N)])
    centres = np.stack([np.cos(psi), np.sin(psi), zc], axis=1)
    wpos_r, wquat = wall_poses(centres, rho_rotor)
    wpos_s, _ = wall_poses(centres, rho_stator)
    wpos = np.concatenate([wpos_r[:_N], wpos_s[_N:]])
    spec.add_numeric(name="pipe_radius", data=[float(rho)])
    spec.add_numeric(name="pipe_stator_radius", data=[float(rho_stator)])
    spec.add_numeric(name="pipe_profile", data=[float(v) for v in np.concatenate([prof_z, prof_r])])
    # wheel centres (the wheel paths) and, in a pipe with obstacles, each wheel's strongest
    # obstacle contact; appended after the six wall-contact sensors of the scene
    wheels = [f"rotor_wheel_{k}" for k in range(_N)] + [f"stator_wheel_{k}" for k in range(_N)]
    for w in wheels:
        spec.add_sensor(name=f"{w}_pos", type=mujoco.mjtSensor.mjSENS_FRAMEPOS,
                        objtype=mujoco.mjtObj.mjOBJ_BODY, objname=w)
    if pipe.deposits or pipe.weld_beads:
        _add_obstacles(spec, pipe, p, contact)
        for w in wheels:
            spec.add_sensor(name=f"{w}_obstacle", type=mujoco.mjtSensor.mjSENS_CONTACT,
                            objtype=mujoco.mjtObj.mjOBJ_GEOM, objname=f"{w}_collision",
                            reftype=mujoco.mjtObj.mjOBJ_BODY, refname="pipe_obstacles",
                            intprm=[OBSTACLE_SENSOR_DATA, OBSTACLE_SENSOR_REDUCE, 1])
    names = [f"wall_rotor_{k}" for k in range(_N)] + [f"wall_stator_{k}" for k in range(_N)]
    for name, pos, q in zip(names, wpos, wquat):
        spec.body(name).pos = pos.tolist()
        spec.body(name).quat = q.tolist()
    key = spec.key("home")
    key.mpos = wpos.ravel().tolist()
    key.mquat = wquat.ravel().tolist()
    if visual_pipe is None:
        visual_pipe = installed("trimesh")
    if visual_pipe:
        v, f = _pipe_mesh(rho)
        mesh = spec.add_mesh(name="pipe_shell", uservert=v.ravel().tolist(), userface=f.ravel().tolist())
        mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL  # open shell; visual only
        spec.worldbody.add_geom(
            name="pipe_visual", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="pipe_shell",
            default=spec.find_default("pipe_visual"),
        )
        for i, zone in enumerate(pipe.friction_zones):   # the zones on the shell, visual only
            zm = _zone_mesh(zone, pipe.radius_at(params, zone.z))
            if zm is None:
                continue
            mz = spec.add_mesh(name=f"friction_zone_{i}_shell", uservert=zm[0].ravel().tolist(),
                               userface=zm[1].ravel().tolist())
            mz.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
            spec.worldbody.add_geom(name=f"friction_zone_{i}", type=mujoco.mjtGeom.mjGEOM_MESH,
                                    meshname=f"friction_zone_{i}_shell", default=spec.find_default("pipe_visual"),
                                    rgba=list(ZONE_RGBA))
    return spec


#: Tyre actuators of each wheel, in this order (the native callback's rows name them so).
TYRE_DIRECTIONS = ("lat", "long", "spin")


def tyre_gears(radius: float, *, axle_along_x: bool) -> dict[str, list[float]]:
    """Gears of a wheel's three tyre actuators in its wall plane's frame (x = the leg's x, y = -the
    leg's y, z = the inward normal): a translation ``d`` and a rotation ``r n_out x d``, so that the
    actuator's velocity is the slip velocity of the wheel's material at the contact point
    ``centre + r n_out`` along ``d`` and its force acts there; the spin gear turns about the normal.
    Rotor wheels have their axle along the leg's x, stator wheels along its y."""
    n_out = np.array([0.0, 0.0, -1.0])
    x, y = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    axle, rolling = (x, y) if axle_along_x else (y, x)
    gear = {d: np.concatenate([v, radius * np.cross(n_out, v)]) for d, v in (("lat", axle), ("long", rolling))}
    gear["spin"] = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    return {k: [float(e) for e in v] for k, v in gear.items()}


def _add_tyre(spec: mujoco.MjSpec, wheel: str, wall: str, radius: float, *, axle_along_x: bool) -> None:
    """A wheel's tyre: a site at its centre, a frame site on its wall plane and the three tyre
    actuators (affine bias only, set at every step by the native callback; :mod:`pipesim.tyres`)."""
    spec.body(wheel).add_site(name=f"{wheel}_centre", pos=[0.0, 0.0, 0.0], size=[0.001, 0, 0], group=4)
    spec.body(wall).add_site(name=f"{wall}_frame", pos=[0.0, 0.0, 0.0], size=[0.001, 0, 0], group=4)
    for d, gear in tyre_gears(radius, axle_along_x=axle_along_x).items():
        act = spec.add_actuator(name=f"{wheel}_tyre_{d}", trntype=mujoco.mjtTrn.mjTRN_SITE,
                                target=f"{wheel}_centre", refsite=f"{wall}_frame", gear=gear)
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.gainprm = [0.0] * 10
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.biasprm = [0.0] * 10
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE


def build_model(params: RobotParams, **kwargs) -> mujoco.MjModel:
    """Compile :func:`build_spec` (same keyword arguments); the keyframe's leg slides sit at
    ``rho - R`` of their ring's starting position (:func:`leg_slide_offset`)."""
    spec = build_spec(params, **kwargs)
    try:
        m = spec.compile()
    except ValueError as exc:      # MuJoCo's compiler: "Error: <what>\nElement name '<name>', id ..."
        what, _, rest = str(exc).removeprefix("Error: ").partition("\n")
        element = rest.split("'")[1] if rest.count("'") >= 2 else ""
        src = Pipe.parse(kwargs.get("pipe", "vertical")).source
        raise ParameterError(f"MuJoCo cannot build the model of parameter set {params.name!r}{params._where()}"
                             f"{f' in the pipe of {src}' if src else ''}: {what.strip()}"
                             f"{f' (element {element!r})' if element else ''}") from None
    key = int(m.key("home").id)
    for kind in ("rotor", "stator"):
        q0 = leg_slide_offset(m, params, ring=kind)
        if q0 != 0.0:
            for k in range(_N):
                m.key_qpos[key, m.joint(f"{kind}_leg_{k}_slide").qposadr[0]] = q0
    return m


def model_pipe_radius(m: mujoco.MjModel) -> float:
    """Inner pipe radius [m] the model was built for (its custom numeric ``pipe_radius``)."""
    return float(m.numeric("pipe_radius").data[0])


def model_radius_profile(m: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """``(z (n,), rho (n,))`` [m]: the radius profile the model was built for (one point: uniform)."""
    data = np.asarray(m.numeric("pipe_profile").data, dtype=float)
    n = data.size // 2
    return data[:n].copy(), data[n:].copy()


def leg_slide_offset(m: mujoco.MjModel, params: RobotParams, ring: str = "rotor") -> float:
    """Slide position ``rho - R`` [m] of the legs of ``ring`` (``"rotor"`` or ``"stator"``) whose
    wheels touch the model's pipe wall at their starting position (spring preloaded to ``F_N``
    at slide 0); negative: compressed."""
    rho = model_pipe_radius(m) if ring == "rotor" else float(m.numeric("pipe_stator_radius").data[0])
    return rho - params.pipe_radius


def rolling_qvel(m: mujoco.MjModel, idx: ModelIndex, params: RobotParams, phi_dot: float,
                 alpha: float, alpha_dot: float = 0.0) -> np.ndarray:
    """Velocity ``qvel`` (nv,) consistent with rolling without slip (Eqs. 1-2) [SI].

    Rotor hinge ``phi_dot``, stator axial velocity ``R tan(alpha) phi_dot``, steering joints and
    input ``alpha_dot``, rotor wheel spins ``-(R/r) phi_dot / cos(alpha)``, stator wheel spins
    ``z_dot / r_s``; everything else zero. ``R`` is the model's pipe radius (the wheels' contact
    radius, :func:`model_pipe_radius`).
    """
    R = model_pipe_radius(m)
    qvel = np.zeros(m.nv)
    zd = R * math.tan(alpha) * phi_dot
    qvel[idx.rotor_dof] = phi_dot
    qvel[idx.stator_dof + 2] = zd
    qvel[idx.steer_dof] = alpha_dot
    qvel[idx.input_dof] = alpha_dot
    qvel[idx.rotor_spin_dof] = -(R / params.wheel_radius) * phi_dot / math.cos(alpha)
    qvel[idx.stator_spin_dof] = zd / params.stator_wheel_radius
    return qvel
