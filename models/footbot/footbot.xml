<!-- Foot-bot (Swarmanoid project), full fidelity. Dimensions and sources: README.md. -->
<mujoco model="footbot">
  <compiler angle="radian" autolimits="true"/>

  <custom>
    <!-- Read by swarm_mj.robots: the robot's kinematic and actuation constants. -->
    <numeric name="wheel_separation" data="0.14"/>
    <numeric name="max_speed" data="0.3"/>
    <numeric name="body_radius" data="0.085"/>
    <numeric name="proximity_range" data="0.10"/>
    <numeric name="camera_range" data="0.5"/>
    <numeric name="gripper_reach" data="0.03"/>
    <numeric name="height" data="0.29"/>
  </custom>

  <default>
    <default class="footbot">
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0"/>
      </default>
      <default class="collision">
        <!-- bit 2: bodies (robots, walls, objects); never the floor -->
        <geom group="3" contype="2" conaffinity="2" rgba="0.6 0.6 0.6 1"/>
      </default>
      <default class="track">
        <!-- Moving-surface contact with the floor only (bit 1). A near-spherical ellipsoid (one contact
             point; a capsule touches at two, and its contact length makes skid-steer slip). Its z
             axis points backward, so surfacevel[2] = v, written at each control tick, moves the
             contact surface backward at v and drives the side forward at v. -->
        <geom type="ellipsoid" size="0.029 0.029 0.0291" group="3" contype="0" conaffinity="1" condim="3"
          friction="1 0.005 0.0001" mass="0.1" rgba="0.15 0.15 0.15 1"/>
      </default>
      <default class="caster">
        <!-- Frictionless support (condim 1 wins through priority), so turning is not braked. -->
        <geom type="sphere" size="0.008" group="3" contype="0" conaffinity="1" condim="1" priority="1"
          mass="0.01"/>
      </default>
      <default class="led">
        <geom type="sphere" size="0.009" group="2" contype="0" conaffinity="0" density="0" rgba="0 0 0 1"/>
      </default>
      <default class="ir">
        <site type="sphere" size="0.004" group="4" rgba="1 0.2 0.2 0.5"/>
      </default>
      <default class="ground">
        <site type="sphere" size="0.004" group="4" rgba="0.2 0.2 1 0.5"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- Frame origin on the floor under the centre, x forward, y left. -->
    <body name="footbot" childclass="footbot">
      <freejoint name="root"/>
      <site name="base" size="0.005" group="4"/>
      <!-- chassis: one collision cylinder, 1.6 kg of the 1.8 kg -->
      <geom name="chassis" class="collision" type="cylinder" size="0.085 0.0685" pos="0 0 0.0785" mass="1.6"/>
      <geom name="chassis_visual" class="visual" type="cylinder" size="0.085 0.0685" pos="0 0 0.0785"
        rgba="0.45 0.45 0.5 1"/>
      <!-- treels: per side a track, touching the floor at one point below its axle -->
      <geom name="track_left" class="track" pos="0 0.07 0.029" zaxis="-1 0 0"/>
      <geom name="track_right" class="track" pos="0 -0.07 0.029" zaxis="-1 0 0"/>
      <geom name="caster_front" class="caster" pos="0.06 0 0.008"/>
      <geom name="caster_back" class="caster" pos="-0.06 0 0.008"/>
      <!-- turret ring with the LEDs, camera tube and beacon -->
      <site name="omni_camera" pos="0 0 0.28" size="0.01" group="4"/>
      <!-- gripper on the front of the turret: two jaws, held objects weld to the body at "gripper" -->
      <site name="gripper" pos="0.095 0 0.04" size="0.006" group="4" rgba="0 1 0 0.6"/>
      <!-- IR proximity and light sensors share the ring of 24 at 0.06 m, the first at 7.5 deg -->
      <site name="ir_00" class="ir" pos="0.0843 0.0111 0.06" zaxis="0.9914 0.1305 0"/>
      <site name="ir_01" class="ir" pos="0.0785 0.0325 0.06" zaxis="0.9239 0.3827 0"/>
      <site name="ir_02" class="ir" pos="0.0674 0.0517 0.06" zaxis="0.7934 0.6088 0"/>
      <site name="ir_03" class="ir" pos="0.0517 0.0674 0.06" zaxis="0.6088 0.7934 0"/>
      <site name="ir_04" class="ir" pos="0.0325 0.0785 0.06" zaxis="0.3827 0.9239 0"/>
      <site name="ir_05" class="ir" pos="0.0111 0.0843 0.06" zaxis="0.1305 0.9914 0"/>
      <site name="ir_06" class="ir" pos="-0.0111 0.0843 0.06" zaxis="-0.1305 0.9914 0"/>
      <site name="ir_07" class="ir" pos="-0.0325 0.0785 0.06" zaxis="-0.3827 0.9239 0"/>
      <site name="ir_08" class="ir" pos="-0.0517 0.0674 0.06" zaxis="-0.6088 0.7934 0"/>
      <site name="ir_09" class="ir" pos="-0.0674 0.0517 0.06" zaxis="-0.7934 0.6088 0"/>
      <site name="ir_10" class="ir" pos="-0.0785 0.0325 0.06" zaxis="-0.9239 0.3827 0"/>
      <site name="ir_11" class="ir" pos="-0.0843 0.0111 0.06" zaxis="-0.9914 0.1305 0"/>
      <site name="ir_12" class="ir" pos="-0.0843 -0.0111 0.06" zaxis="-0.9914 -0.1305 0"/>
      <site name="ir_13" class="ir" pos="-0.0785 -0.0325 0.06" zaxis="-0.9239 -0.3827 0"/>
      <site name="ir_14" class="ir" pos="-0.0674 -0.0517 0.06" zaxis="-0.7934 -0.6088 0"/>
      <site name="ir_15" class="ir" pos="-0.0517 -0.0674 0.06" zaxis="-0.6088 -0.7934 0"/>
      <site name="ir_16" class="ir" pos="-0.0325 -0.0785 0.06" zaxis="-0.3827 -0.9239 0"/>
      <site name="ir_17" class="ir" pos="-0.0111 -0.0843 0.06" zaxis="-0.1305 -0.9914 0"/>
      <site name="ir_18" class="ir" pos="0.0111 -0.0843 0.06" zaxis="0.1305 -0.9914 0"/>
      <site name="ir_19" class="ir" pos="0.0325 -0.0785 0.06" zaxis="0.3827 -0.9239 0"/>
      <site name="ir_20" class="ir" pos="0.0517 -0.0674 0.06" zaxis="0.6088 -0.7934 0"/>
      <site name="ir_21" class="ir" pos="0.0674 -0.0517 0.06" zaxis="0.7934 -0.6088 0"/>
      <site name="ir_22" class="ir" pos="0.0785 -0.0325 0.06" zaxis="0.9239 -0.3827 0"/>
      <site name="ir_23" class="ir" pos="0.0843 -0.0111 0.06" zaxis="0.9914 -0.1305 0"/>
      <!-- ground sensors: 4 motor-ground and 8 base-ground, under the chassis -->
      <site name="ground_motor_0" class="ground" pos="0.0389 0.0389 0.005"/>
      <site name="ground_motor_1" class="ground" pos="-0.0389 0.0389 0.005"/>
      <site name="ground_motor_2" class="ground" pos="-0.0389 -0.0389 0.005"/>
      <site name="ground_motor_3" class="ground" pos="0.0389 -0.0389 0.005"/>
      <site name="ground_base_0" class="ground" pos="0.0693 0.0287 0.005"/>
      <site name="ground_base_1" class="ground" pos="0.0287 0.0693 0.005"/>
      <site name="ground_base_2" class="ground" pos="-0.0287 0.0693 0.005"/>
      <site name="ground_base_3" class="ground" pos="-0.0693 0.0287 0.005"/>
      <site name="ground_base_4" class="ground" pos="-0.0693 -0.0287 0.005"/>
      <site name="ground_base_5" class="ground" pos="-0.0287 -0.0693 0.005"/>
      <site name="ground_base_6" class="ground" pos="0.0287 -0.0693 0.005"/>
      <site name="ground_base_7" class="ground" pos="0.0693 -0.0287 0.005"/>
      <!-- The shell: every visual geom but the chassis, in a massless child body without a joint.
           It renders and moves with the robot, but MuJoCo's broadphase skips a body with no
           colliding geom: this halves the cost of a physics step (see README.md). -->
      <body name="shell">
        <geom name="track_left_visual" class="visual" type="box" size="0.06 0.012 0.029" pos="0 0.07 0.029"
          rgba="0.1 0.1 0.1 1"/>
        <geom name="track_right_visual" class="visual" type="box" size="0.06 0.012 0.029" pos="0 -0.07 0.029"
          rgba="0.1 0.1 0.1 1"/>
        <geom name="turret" class="visual" type="cylinder" size="0.08 0.008" pos="0 0 0.155" rgba="0.9 0.9 0.9 0.3"/>
        <geom name="led_00" class="led" pos="0.0802 0.0215 0.155"/>
        <geom name="led_01" class="led" pos="0.0587 0.0587 0.155"/>
        <geom name="led_02" class="led" pos="0.0215 0.0802 0.155"/>
        <geom name="led_03" class="led" pos="-0.0215 0.0802 0.155"/>
        <geom name="led_04" class="led" pos="-0.0587 0.0587 0.155"/>
        <geom name="led_05" class="led" pos="-0.0802 0.0215 0.155"/>
        <geom name="led_06" class="led" pos="-0.0802 -0.0215 0.155"/>
        <geom name="led_07" class="led" pos="-0.0587 -0.0587 0.155"/>
        <geom name="led_08" class="led" pos="-0.0215 -0.0802 0.155"/>
        <geom name="led_09" class="led" pos="0.0215 -0.0802 0.155"/>
        <geom name="led_10" class="led" pos="0.0587 -0.0587 0.155"/>
        <geom name="led_11" class="led" pos="0.0802 -0.0215 0.155"/>
        <geom name="camera_tube" class="visual" type="cylinder" size="0.03 0.06" pos="0 0 0.223" rgba="0.8 0.9 1 0.3"/>
        <geom name="beacon" class="led" type="cylinder" size="0.02 0.006" pos="0 0 0.283"/>
        <geom name="gripper_jaw_upper" class="visual" type="box" size="0.012 0.015 0.003" pos="0.095 0 0.052"
          rgba="0.3 0.3 0.3 1"/>
        <geom name="gripper_jaw_lower" class="visual" type="box" size="0.012 0.015 0.003" pos="0.095 0 0.028"
          rgba="0.3 0.3 0.3 1"/>
      </body>
    </body>
  </worldbody>

  <sensor>
    <rangefinder name="ir_00" site="ir_00" cutoff="0.10"/>
    <rangefinder name="ir_01" site="ir_01" cutoff="0.10"/>
    <rangefinder name="ir_02" site="ir_02" cutoff="0.10"/>
    <rangefinder name="ir_03" site="ir_03" cutoff="0.10"/>
    <rangefinder name="ir_04" site="ir_04" cutoff="0.10"/>
    <rangefinder name="ir_05" site="ir_05" cutoff="0.10"/>
    <rangefinder name="ir_06" site="ir_06" cutoff="0.10"/>
    <rangefinder name="ir_07" site="ir_07" cutoff="0.10"/>
    <rangefinder name="ir_08" site="ir_08" cutoff="0.10"/>
    <rangefinder name="ir_09" site="ir_09" cutoff="0.10"/>
    <rangefinder name="ir_10" site="ir_10" cutoff="0.10"/>
    <rangefinder name="ir_11" site="ir_11" cutoff="0.10"/>
    <rangefinder name="ir_12" site="ir_12" cutoff="0.10"/>
    <rangefinder name="ir_13" site="ir_13" cutoff="0.10"/>
    <rangefinder name="ir_14" site="ir_14" cutoff="0.10"/>
    <rangefinder name="ir_15" site="ir_15" cutoff="0.10"/>
    <rangefinder name="ir_16" site="ir_16" cutoff="0.10"/>
    <rangefinder name="ir_17" site="ir_17" cutoff="0.10"/>
    <rangefinder name="ir_18" site="ir_18" cutoff="0.10"/>
    <rangefinder name="ir_19" site="ir_19" cutoff="0.10"/>
    <rangefinder name="ir_20" site="ir_20" cutoff="0.10"/>
    <rangefinder name="ir_21" site="ir_21" cutoff="0.10"/>
    <rangefinder name="ir_22" site="ir_22" cutoff="0.10"/>
    <rangefinder name="ir_23" site="ir_23" cutoff="0.10"/>
  </sensor>
</mujoco>
