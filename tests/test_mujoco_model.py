"""MuJoCo model hygiene and lumped quantities (issue 3).

Tolerances and their reasons are written beside each comparison.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from pipesim.dynamics.corrected import CorrectedModel
from pipesim.multibody.mjcf import ModelIndex, build_model, build_spec, models_root, rolling_qvel, wall_poses
from pipesim.params import load_params
from pipesim.plants.mujoco_plant import MujocoPlant

pytestmark = pytest.mark.mujoco

PIPES = ["vertical", "horizontal", math.radians(30)]
SCENE_FILES = ["scene_vertical.xml", "scene_horizontal.xml", "scene_inclined.xml"]


def test_model_folder_has_readme_changelog_and_no_keep_file():
    folder = models_root() / "pipesim_robot"
    for name in ["README.md", "CHANGELOG.md", "robot.xml", *SCENE_FILES]:
        assert (folder / name).is_file(), f"{name} missing from {folder}"
    assert not (models_root() / ".keep").exists()


@pytest.mark.parametrize("scene", SCENE_FILES)
def test_raw_scene_files_compile_and_rest_without_warnings(scene):
    """The XML alone (Table 1 placeholders) is a valid model: 0.5 s at rest from `home`, no warning."""
    m = mujoco.MjModel.from_xml_path(str(models_root() / "pipesim_robot" / scene))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_step(m, d, int(0.5 / m.opt.timestep))
    assert [w.number for w in d.warning] == [0] * len(d.warning)
    assert np.isfinite(d.qpos).all()


@pytest.mark.parametrize("params_name", ["table1", "table3"])
@pytest.mark.parametrize("pipe", PIPES, ids=["vertical", "horizontal", "inclined30"])
def test_scene_steps_one_second_under_random_controls(params_name, pipe):
    """1 s of piecewise-constant random controls inside ctrlrange (resampled every 10 ms), walls
    following the wheels: no MuJoCo warning, finite state. Failure checks are off: random steering
    torques may well make the robot slip, which is not what this test is about."""
    p = load_params(params_name)
    plant = MujocoPlant(p, pipe=pipe, actuator_limits=(1.0, 1e-4), check_failures=False)
    m, d = plant.model, plant.data
    assert m.actuator_ctrllimited.all()
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    rng = np.random.default_rng(3)
    plant.reset(np.zeros(4))
    for k in range(1000):
        if k % 10 == 0:
            u = rng.uniform(lo, hi)
        plant.step(u)
        assert not d.warning.number.any(), [mujoco.mjtWarning(i).name for i, w in enumerate(d.warning) if w.number]
    assert np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()


def test_every_element_is_named_and_names_are_unique():
    m = build_model(load_params("table1"), pipe="vertical")
    kinds = {
        "body": (m.nbody, mujoco.mjtObj.mjOBJ_BODY), "joint": (m.njnt, mujoco.mjtObj.mjOBJ_JOINT),
        "geom": (m.ngeom, mujoco.mjtObj.mjOBJ_GEOM), "site": (m.nsite, mujoco.mjtObj.mjOBJ_SITE),
        "camera": (m.ncam, mujoco.mjtObj.mjOBJ_CAMERA), "light": (m.nlight, mujoco.mjtObj.mjOBJ_LIGHT),
        "mesh": (m.nmesh, mujoco.mjtObj.mjOBJ_MESH), "texture": (m.ntex, mujoco.mjtObj.mjOBJ_TEXTURE),
        "equality": (m.neq, mujoco.mjtObj.mjOBJ_EQUALITY), "actuator": (m.nu, mujoco.mjtObj.mjOBJ_ACTUATOR),
        "sensor": (m.nsensor, mujoco.mjtObj.mjOBJ_SENSOR), "key": (m.nkey, mujoco.mjtObj.mjOBJ_KEY),
    }
    for kind, (n, obj) in kinds.items():
        names = [mujoco.mj_id2name(m, obj, i) for i in range(n)]
        if kind == "body":
            names = names[1:]  # the world body is MuJoCo's own
        assert all(names), f"unnamed {kind}: {names}"
        assert all(nm == nm.lower() and " " not in nm for nm in names), f"{kind} names not snake_case: {names}"
        assert len(set(names)) == len(names), f"duplicate {kind} names"
    for name in ("phi", "phi_dot", "alpha", "alpha_dot", "stator_origin_pos", "stator_origin_linvel"):
        assert m.sensor(name).id >= 0
    assert {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(m.ncam)} == {"stator_tracking", "overview"}
    assert m.key("home").id == 0


def test_every_body_has_explicit_inertial_in_the_robot_file():
    text = (models_root() / "pipesim_robot" / "robot.xml").read_text()
    assert text.count("<body ") == text.count("<inertial ")
    assert '<compiler angle="radian" autolimits="true"/>' in text


def test_builder_writes_parameters_and_timestep():
    p = load_params("table3")
    m = build_model(p, pipe="vertical", timestep=2.5e-4)
    assert m.opt.timestep == 2.5e-4
    np.testing.assert_allclose(m.opt.gravity, [0.0, 0.0, -p.gravity], atol=1e-12)
    m_h = build_model(p, pipe="horizontal")
    np.testing.assert_allclose(m_h.opt.gravity, [-p.gravity, 0.0, 0.0], atol=1e-12)
    assert m.geom("rotor_wheel_0_collision").size[0] == p.wheel_radius
    assert m.geom("rotor_wheel_0_collision").friction[0] == p.wall_friction
    assert m.body("rotor_leg_1").pos == pytest.approx([p.leg_length * math.cos(2 * math.pi / 3),
                                                       p.leg_length * math.sin(2 * math.pi / 3), 0.0])
    assert m.jnt_stiffness[m.joint("rotor_leg_2_slide").id] == p.spring_stiffness
    assert m.dof_damping[m.joint("rotor_hinge").dofadr[0]] == p.rotor_damping
    # the builder refuses a contact time constant below 2 x timestep (MuJoCo's stability rule)
    from pipesim.errors import ConfigError
    from pipesim.multibody.mjcf import ContactSettings
    with pytest.raises(ConfigError, match="at least 2 x timestep"):
        build_spec(p, timestep=1e-3, contact=ContactSettings(timeconst=1e-3))


def test_wall_poses_put_the_plane_normal_on_the_axis():
    """The plane's local z (normal) is -e_r and it passes through R e_r: exact to 1e-12 (algebra)."""
    psi = np.array([0.0, 0.7, 2.1, -2.9, 3.1, -0.2])
    centres = np.stack([0.1 * np.cos(psi), 0.1 * np.sin(psi), np.linspace(0, 1, 6)], axis=1)
    pos, quat = wall_poses(centres, 0.12)
    for k in range(6):
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, quat[k])
        mat = mat.reshape(3, 3)
        e_r = np.array([math.cos(psi[k]), math.sin(psi[k]), 0.0])
        np.testing.assert_allclose(mat[:, 2], -e_r, atol=1e-12)
        np.testing.assert_allclose(mat[:, 0], [0, 0, 1], atol=1e-12)
        np.testing.assert_allclose(pos[k, :2], 0.12 * e_r[:2], atol=1e-12)


def _mass_matrix(params, alpha):
    m = build_model(params, pipe="horizontal", gravity=False, visual_pipe=False)
    d = mujoco.MjData(m)
    idx = ModelIndex.from_model(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    d.qpos[idx.steer_qpos] = alpha
    d.qpos[idx.input_qpos] = alpha
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    return m, idx, M


@pytest.mark.parametrize("params_name", ["table1", "table3", "table3_actuated"])
def test_lumped_quantities_equal_the_compiled_model(params_name):
    """v^T M v of the compiled model against the corrected model's lumped quantities (with the
    motors' armatures on table3_actuated: the joints' armature against the model's n^2 J_m).

    Tolerance rtol 1e-9: both sides are the same algebra of the same numbers (MuJoCo sums body
    inertias in double precision); any modelling difference (a wrong axis, a missing body, an
    inertia the compiler altered) shows at 1e-3 or more.
    """
    p = load_params(params_name)
    cm = CorrectedModel(p, pipe="horizontal", gravity=False)
    for alpha in (0.0, 0.3, 0.7, 1.2):
        m, idx, M = _mass_matrix(p, alpha)
        v_phi = rolling_qvel(m, idx, p, 1.0, alpha)
        v_alpha = rolling_qvel(m, idx, p, 0.0, alpha, alpha_dot=1.0)
        assert v_phi @ M @ v_phi == pytest.approx(float(cm.mass_phi(alpha)), rel=1e-9), f"m_phi at alpha={alpha}"
        assert v_alpha @ M @ v_alpha == pytest.approx(p.steer_total_inertia + p.steer_armature, rel=1e-9)
        # the corrected model's mass matrix is diagonal in (phi, alpha): cross term 0 (to 1e-12 of the diagonal)
        assert abs(v_phi @ M @ v_alpha) < 1e-12 * cm.mass_phi(alpha)
    a = idx.stator_dof + 2
    assert M[a, a] == pytest.approx(p.translating_mass, rel=1e-12)
    for dof in idx.rotor_spin_dof:
        assert M[dof, dof] == pytest.approx(p.wheel_spin_inertia, rel=1e-9)
    for dof in idx.stator_spin_dof:
        assert M[dof, dof] == pytest.approx(p.stator_wheel_spin_inertia, rel=1e-9)
    assert m.body_mass[m.body("rotor_wheel_0").id] == p.wheel_mass
    assert sum(m.body_mass) == pytest.approx(p.translating_mass, rel=1e-12)
