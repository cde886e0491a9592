<!--
  Vertical pipe: the robot climbs along +z against gravity. Pipe axis = world z (as in every pipesim scene); gravity along -z.
  Structure only: the builder (pipesim.multibody.mjcf.build_spec) writes the pipe radius (default R = b + r)
  into the wall planes and the keyframe, the visual pipe mesh (trimesh), gravity, the timestep
  and the contact settings from a RobotParams. Placeholder numbers are Table 1's (R = 0.12 m).

  The wall: one tangent plane per wheel on a mocap body (mocap bodies have zero velocity, so
  the wall is still). pipesim.plants.mujoco_plant moves each plane to its wheel's azimuth; the
  plane's collision bits pair it with its own wheel only. A smooth pipe, one contact per wheel.
-->
<mujoco model="pipesim_vertical">
  <include file="robot.xml"/>

  <option timestep="0.0005" gravity="0 0 -9.8" integrator="implicitfast" cone="elliptic" impratio="10"/>

  <statistic center="0 0 0.1" extent="0.5"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-20" offwidth="1280" offheight="720"/>
  </visual>

  <default>
    <default class="wall">
      <!-- friction and solref: set from params / ContactSettings by the builder -->
      <geom type="plane" size="0.03 0.03 0.01" group="4" contype="0" condim="3" friction="1.5 0 0" rgba="0.5 0.8 0.5 0.3"/>
    </default>
    <default class="pipe_visual">
      <geom group="1" contype="0" conaffinity="0" density="0" rgba="0.6 0.7 0.8 0.25"/>
    </default>
  </default>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
  </asset>

  <worldbody>
    <light name="key_light" pos="0 -1 2" dir="0 0.5 -1" directional="true"/>
    <light name="fill_light" pos="1 1 1" dir="-1 -1 -1" diffuse="0.3 0.3 0.3"/>
    <camera name="overview" pos="0.45 -0.45 0.3" xyaxes="0.7071 0.7071 0 -0.25 0.25 0.935"/>
    <body name="wall_rotor_0" mocap="true" pos="0.12 0 0.12" quat="0.7071068 0 -0.7071068 0">
      <geom name="wall_rotor_0_plane" class="wall" conaffinity="2"/>
    </body>
    <body name="wall_rotor_1" mocap="true" pos="-0.06 0.103923 0.12" quat="0.3535534 0.6123724 -0.3535534 0.6123724">
      <geom name="wall_rotor_1_plane" class="wall" conaffinity="4"/>
    </body>
    <body name="wall_rotor_2" mocap="true" pos="-0.06 -0.103923 0.12" quat="-0.3535534 0.6123724 0.3535534 0.6123724">
      <geom name="wall_rotor_2_plane" class="wall" conaffinity="8"/>
    </body>
    <body name="wall_stator_0" mocap="true" pos="0.12 0 0" quat="0.7071068 0 -0.7071068 0">
      <geom name="wall_stator_0_plane" class="wall" conaffinity="16"/>
    </body>
    <body name="wall_stator_1" mocap="true" pos="-0.06 0.103923 0" quat="0.3535534 0.6123724 -0.3535534 0.6123724">
      <geom name="wall_stator_1_plane" class="wall" conaffinity="32"/>
    </body>
    <body name="wall_stator_2" mocap="true" pos="-0.06 -0.103923 0" quat="-0.3535534 0.6123724 0.3535534 0.6123724">
      <geom name="wall_stator_2_plane" class="wall" conaffinity="64"/>
    </body>
    <!-- visual pipe: a cut-away shell mesh built with trimesh is added here by the builder -->
  </worldbody>

  <sensor>
    <!-- per wheel: found (1), force in the contact frame (3, normal first), slip velocity (3) -->
    <contact name="rotor_wheel_0_contact" geom1="rotor_wheel_0_collision" geom2="wall_rotor_0_plane" num="1" data="found force linvel"/>
    <contact name="rotor_wheel_1_contact" geom1="rotor_wheel_1_collision" geom2="wall_rotor_1_plane" num="1" data="found force linvel"/>
    <contact name="rotor_wheel_2_contact" geom1="rotor_wheel_2_collision" geom2="wall_rotor_2_plane" num="1" data="found force linvel"/>
    <contact name="stator_wheel_0_contact" geom1="stator_wheel_0_collision" geom2="wall_stator_0_plane" num="1" data="found force linvel"/>
    <contact name="stator_wheel_1_contact" geom1="stator_wheel_1_collision" geom2="wall_stator_1_plane" num="1" data="found force linvel"/>
    <contact name="stator_wheel_2_contact" geom1="stator_wheel_2_collision" geom2="wall_stator_2_plane" num="1" data="found force linvel"/>
  </sensor>

  <keyframe>
    <!-- robot at rest at z = 0, phi = alpha = 0; mocap walls at the wheels' azimuths -->
    <key name="home" qpos="0 0 0 1 0 0 0  0 0  0 0  0 0  0 0  0 0 0  0 0 0  0 0 0"
         mpos="0.12 0 0.12  -0.06 0.103923 0.12  -0.06 -0.103923 0.12  0.12 0 0  -0.06 0.103923 0  -0.06 -0.103923 0"
         mquat="0.7071068 0 -0.7071068 0  0.3535534 0.6123724 -0.3535534 0.6123724  -0.3535534 0.6123724 0.3535534 0.6123724  0.7071068 0 -0.7071068 0  0.3535534 0.6123724 -0.3535534 0.6123724  -0.3535534 0.6123724 0.3535534 0.6123724"/>
  </keyframe>
</mujoco>
