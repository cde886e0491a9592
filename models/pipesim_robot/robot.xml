<!--
  pipesim_robot: steerable screw-drive in-pipe robot (Tourajzadeh et al. 2020).

  Frame: the pipe axis is the world z axis in every scene; a scene tilts gravity, not the pipe.
  This file holds the STRUCTURE of the robot. Every parameter-derived number below (masses,
  inertias, radii, leg positions, spring stiffness and preload, damping, friction) is a
  placeholder with Table 1's value and is overwritten from a RobotParams by
  pipesim.mujoco_model.build_spec (one source of truth: src/pipesim/data/params/*.toml).

  Kinematic tree (matches the docstring of pipesim.dynamics.corrected):
    stator (free)                     hull + 3 passive legs, each: radial slide (spring) -> wheel spin
      rotor (hinge about z, angle phi)  hull, driven by actuator rotor_motor (T_m)
        steer_input (hinge, radial axis) differential input gear, driven by steer_motor (T_s)
        rotor_leg_k (radial slide + steering hinge about the same radial axis, angle alpha)
          rotor_wheel_k (spin hinge about the axle)
  Leg frames: x = pipe axis, z = radial outward (the leg axis), y = z cross x.
  Wheels collide as spheres (one contact with the tangent wall plane of the scene); collision
  bit k+1 (rotor wheels) and 4+k (stator wheels) pair each wheel with its own wall plane.
-->
<mujoco model="pipesim_robot">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="pipesim_robot">
      <geom contype="0" conaffinity="0"/>
      <joint damping="0" armature="0" frictionloss="0"/>
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0"/>
      </default>
      <default class="wheel_collision">
        <!-- friction, solref: set from params / ContactSettings by the builder -->
        <geom type="sphere" group="3" condim="3" conaffinity="0" density="0" friction="1.5 0 0"/>
      </default>
      <default class="leg_slide">
        <!-- stiffness = spring_stiffness, springref = F_N / k + rest penetration (builder) -->
        <joint type="slide" axis="0 0 1" stiffness="3000" springref="0.005"/>
      </default>
      <default class="steer">
        <joint type="hinge" axis="0 0 1"/>
      </default>
      <default class="spin">
        <joint type="hinge" axis="1 0 0"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="stator" childclass="pipesim_robot">
      <freejoint name="stator_free"/>
      <!-- mass = stator_mass; transverse/polar inertia: solid cylinder of radius b/2, length 0.1 m (chosen) -->
      <inertial pos="0 0 0" mass="1" diaginertia="0.0014 0.0014 0.00125"/>
      <geom name="stator_hull" class="visual" type="cylinder" size="0.05 0.05" rgba="0.55 0.55 0.6 1"/>
      <site name="stator_origin" pos="0 0 0" size="0.005"/>
      <camera name="stator_tracking" mode="track" pos="0.35 -0.35 0.3" xyaxes="0.7071 0.7071 0 -0.3 0.3 0.905"/>

      <body name="stator_leg_0" pos="0.1 0 0" xyaxes="0 0 1 0 -1 0">
        <inertial pos="0 0 0" mass="0.002" diaginertia="1e-8 1e-8 1e-8"/>
        <joint name="stator_leg_0_slide" class="leg_slide"/>
        <geom name="stator_leg_0_rod" class="visual" type="capsule" fromto="0 0 -0.05 0 0 0" size="0.004" rgba="0.3 0.3 0.3 1"/>
        <body name="stator_wheel_0">
          <inertial pos="0 0 0" mass="0.002" diaginertia="5e-10 1e-9 5e-10"/>
          <joint name="stator_wheel_0_spin" class="spin" axis="0 -1 0"/>
          <geom name="stator_wheel_0_collision" class="wheel_collision" size="0.02" contype="16"/>
          <geom name="stator_wheel_0_visual" class="visual" type="cylinder" size="0.02 0.004" quat="0.7071068 0.7071068 0 0" rgba="0.15 0.15 0.15 1"/>
        </body>
      </body>
      <body name="stator_leg_1" pos="-0.05 0.0866025 0" xyaxes="0 0 1 0.8660254 0.5 0">
        <inertial pos="0 0 0" mass="0.002" diaginertia="1e-8 1e-8 1e-8"/>
        <joint name="stator_leg_1_slide" class="leg_slide"/>
        <geom name="stator_leg_1_rod" class="visual" type="capsule" fromto="0 0 -0.05 0 0 0" size="0.004" rgba="0.3 0.3 0.3 1"/>
        <body name="stator_wheel_1">
          <inertial pos="0 0 0" mass="0.002" diaginertia="5e-10 1e-9 5e-10"/>
          <joint name="stator_wheel_1_spin" class="spin" axis="0 -1 0"/>
          <geom name="stator_wheel_1_collision" class="wheel_collision" size="0.02" contype="32"/>
          <geom name="stator_wheel_1_visual" class="visual" type="cylinder" size="0.02 0.004" quat="0.7071068 0.7071068 0 0" rgba="0.15 0.15 0.15 1"/>
        </body>
      </body>
      <body name="stator_leg_2" pos="-0.05 -0.0866025 0" xyaxes="0 0 1 -0.8660254 0.5 0">
        <inertial pos="0 0 0" mass="0.002" diaginertia="1e-8 1e-8 1e-8"/>
        <joint name="stator_leg_2_slide" class="leg_slide"/>
        <geom name="stator_leg_2_rod" class="visual" type="capsule" fromto="0 0 -0.05 0 0 0" size="0.004" rgba="0.3 0.3 0.3 1"/>
        <body name="stator_wheel_2">
          <inertial pos="0 0 0" mass="0.002" diaginertia="5e-10 1e-9 5e-10"/>
          <joint name="stator_wheel_2_spin" class="spin" axis="0 -1 0"/>
          <geom name="stator_wheel_2_collision" class="wheel_collision" size="0.02" contype="64"/>
          <geom name="stator_wheel_2_visual" class="visual" type="cylinder" size="0.02 0.004" quat="0.7071068 0.7071068 0 0" rgba="0.15 0.15 0.15 1"/>
        </body>
      </body>

      <body name="rotor" pos="0 0 0.12">
        <joint name="rotor_hinge" type="hinge" axis="0 0 1"/>
        <!-- mass and polar inertia (z) = rotor_mass, rotor_polar_inertia; transverse 0.6 I_B (chosen) -->
        <inertial pos="0 0 0" mass="1" diaginertia="6e-5 6e-5 1e-4"/>
        <geom name="rotor_hull" class="visual" type="cylinder" size="0.04 0.03" rgba="0.8 0.45 0.1 1"/>
        <geom name="rotor_marker" class="visual" type="box" pos="0.045 0 0" size="0.005 0.005 0.03" rgba="0.1 0.1 0.8 1"/>

        <body name="steer_input">
          <!-- the differential's input gear on the axis, isotropic: steer_input_mass, steer_input_inertia -->
          <inertial pos="0 0 0" mass="0.001" diaginertia="1e-9 1e-9 1e-9"/>
          <joint name="steer_input_hinge" type="hinge" axis="1 0 0"/>
          <geom name="steer_input_gear" class="visual" type="cylinder" size="0.012 0.004" quat="0.7071068 0 0.7071068 0" rgba="0.9 0.8 0.2 1"/>
        </body>

        <body name="rotor_leg_0" pos="0.1 0 0" xyaxes="0 0 1 0 -1 0">
          <!-- fork + slider: leg_mass, isotropic leg_axial_inertia = I_wheel - I_WZ, CoM at the wheel centre -->
          <inertial pos="0 0 0" mass="0.002" diaginertia="1e-8 1e-8 1e-8"/>
          <joint name="rotor_leg_0_slide" class="leg_slide"/>
          <joint name="rotor_leg_0_steer" class="steer"/>
          <geom name="rotor_leg_0_rod" class="visual" type="capsule" fromto="0 0 -0.06 0 0 0" size="0.004" rgba="0.3 0.3 0.3 1"/>
          <body name="rotor_wheel_0">
            <!-- wheel_mass; spin (x) = I_WX, diametral (y, z) = I_WZ -->
            <inertial pos="0 0 0" mass="0.01" diaginertia="1e-8 1e-8 1e-8"/>
            <joint name="rotor_wheel_0_spin" class="spin"/>
            <geom name="rotor_wheel_0_collision" class="wheel_collision" size="0.02" contype="2"/>
            <geom name="rotor_wheel_0_visual" class="visual" type="cylinder" size="0.02 0.005" quat="0.7071068 0 0.7071068 0" rgba="0.1 0.1 0.1 1"/>
          </body>
        </body>
        <body name="rotor_leg_1" pos="-0.05 0.0866025 0" xyaxes="0 0 1 0.8660254 0.5 0">
          <inertial pos="0 0 0" mass="0.002" diaginertia="1e-8 1e-8 1e-8"/>
          <joint name="rotor_leg_1_slide" class="leg_slide"/>
          <joint name="rotor_leg_1_steer" class="steer"/>
          <geom name="rotor_leg_1_rod" class="visual" type="capsule" fromto="0 0 -0.06 0 0 0" size="0.004" rgba="0.3 0.3 0.3 1"/>
          <body name="rotor_wheel_1">
            <inertial pos="0 0 0" mass="0.01" diaginertia="1e-8 1e-8 1e-8"/>
            <joint name="rotor_wheel_1_spin" class="spin"/>
            <geom name="rotor_wheel_1_collision" class="wheel_collision" size="0.02" contype="4"/>
            <geom name="rotor_wheel_1_visual" class="visual" type="cylinder" size="0.02 0.005" quat="0.7071068 0 0.7071068 0" rgba="0.1 0.1 0.1 1"/>
          </body>
        </body>
        <body name="rotor_leg_2" pos="-0.05 -0.0866025 0" xyaxes="0 0 1 -0.8660254 0.5 0">
          <inertial pos="0 0 0" mass="0.002" diaginertia="1e-8 1e-8 1e-8"/>
          <joint name="rotor_leg_2_slide" class="leg_slide"/>
          <joint name="rotor_leg_2_steer" class="steer"/>
          <geom name="rotor_leg_2_rod" class="visual" type="capsule" fromto="0 0 -0.06 0 0 0" size="0.004" rgba="0.3 0.3 0.3 1"/>
          <body name="rotor_wheel_2">
            <inertial pos="0 0 0" mass="0.01" diaginertia="1e-8 1e-8 1e-8"/>
            <joint name="rotor_wheel_2_spin" class="spin"/>
            <geom name="rotor_wheel_2_collision" class="wheel_collision" size="0.02" contype="8"/>
            <geom name="rotor_wheel_2_visual" class="visual" type="cylinder" size="0.02 0.005" quat="0.7071068 0 0.7071068 0" rgba="0.1 0.1 0.1 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <!-- the bevel-gear differential: every steering angle equals the input angle (stiff solref, builder) -->
    <joint name="steer_0_follow" joint1="rotor_leg_0_steer" joint2="steer_input_hinge" polycoef="0 1 0 0 0" solref="0.001 1"/>
    <joint name="steer_1_follow" joint1="rotor_leg_1_steer" joint2="steer_input_hinge" polycoef="0 1 0 0 0" solref="0.001 1"/>
    <joint name="steer_2_follow" joint1="rotor_leg_2_steer" joint2="steer_input_hinge" polycoef="0 1 0 0 0" solref="0.001 1"/>
  </equality>

  <actuator>
    <!-- torques [N m]; no limits by default (the builder can set forcerange/ctrlrange) -->
    <motor name="rotor_motor" joint="rotor_hinge" gear="1"/>
    <motor name="steer_motor" joint="steer_input_hinge" gear="1"/>
  </actuator>

  <sensor>
    <jointpos name="phi" joint="rotor_hinge"/>
    <jointvel name="phi_dot" joint="rotor_hinge"/>
    <jointpos name="alpha" joint="steer_input_hinge"/>
    <jointvel name="alpha_dot" joint="steer_input_hinge"/>
    <!-- axial position and velocity: the z components (pipe axis) of these -->
    <framepos name="stator_origin_pos" objtype="site" objname="stator_origin"/>
    <framelinvel name="stator_origin_linvel" objtype="site" objname="stator_origin"/>
    <jointpos name="rotor_leg_0_steer_pos" joint="rotor_leg_0_steer"/>
    <jointpos name="rotor_leg_1_steer_pos" joint="rotor_leg_1_steer"/>
    <jointpos name="rotor_leg_2_steer_pos" joint="rotor_leg_2_steer"/>
  </sensor>
</mujoco>
