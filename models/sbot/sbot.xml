<!-- s-bot (Swarm-bots project), full fidelity. Dimensions and sources: README.md. -->
<mujoco model="sbot">
  <compiler angle="radian" autolimits="true"/>

  <custom>
    <!-- Read by swarm_mj.robots: the robot's kinematic and actuation constants. -->
    <numeric name="wheel_separation" data="0.082"/>
    <numeric name="max_speed" data="0.3"/>
    <numeric name="body_radius" data="0.058"/>
    <numeric name="proximity_range" data="0.15"/>
    <numeric name="camera_range" data="0.6"/>
    <numeric name="gripper_reach" data="0.03"/>
    <numeric name="height" data="0.19"/>
  </custom>

  <default>
    <default class="sbot">
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0"/>
      </default>
      <default class="collision">
        <geom group="3" contype="2" conaffinity="2" rgba="0.6 0.6 0.6 1"/>
      </default>
      <default class="track">
        <!-- Moving-surface contacts with the floor only; surfacevel[2] is the side's speed. -->
        <geom group="3" contype="0" conaffinity="1" condim="3" friction="1 0.005 0.0001" mass="0.03"
          rgba="0.15 0.15 0.15 1"/>
      </default>
      <default class="caster">
        <geom type="sphere" size="0.006" group="3" contype="0" conaffinity="1" condim="1" priority="1"
          mass="0.005"/>
      </default>
      <default class="led">
        <geom type="sphere" size="0.007" group="2" contype="0" conaffinity="0" density="0" rgba="0 0 0 1"/>
      </default>
      <default class="ir">
        <site type="sphere" size="0.003" group="4" rgba="1 0.2 0.2 0.5"/>
      </default>
      <default class="ground">
        <site type="sphere" size="0.003" group="4" rgba="0.2 0.2 1 0.5"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="sbot" childclass="sbot">
      <freejoint name="root"/>
      <site name="base" size="0.004" group="4"/>
      <geom name="chassis" class="collision" type="cylinder" size="0.058 0.045" pos="0 0 0.055" mass="0.52"/>
      <geom name="chassis_visual" class="visual" type="cylinder" size="0.058 0.045" pos="0 0 0.055"
        rgba="0.45 0.45 0.5 1"/>
      <!-- treels: per side a track and a wheel beside it, driven together. Each geom's z axis points
           backward (fromto runs back to front), so surfacevel[2] = v moves the contact surface
           backward at v and drives the robot forward at v. Track and wheel are near-spherical
           ellipsoids: a sphere's frame is not kept by the compiler, and an ellipsoid touches the
           floor at one point where a capsule touches at two (fewer contacts, less skid-steer slip). -->
      <geom name="track_left" class="track" type="ellipsoid" size="0.02 0.02 0.0201" pos="0 0.035 0.02" zaxis="-1 0 0"/>
      <geom name="track_right" class="track" type="ellipsoid" size="0.02 0.02 0.0201" pos="0 -0.035 0.02" zaxis="-1 0 0"/>
      <geom name="wheel_left" class="track" type="ellipsoid" size="0.02 0.02 0.0201" pos="0 0.047 0.02" zaxis="-1 0 0"/>
      <geom name="wheel_right" class="track" type="ellipsoid" size="0.02 0.02 0.0201" pos="0 -0.047 0.02" zaxis="-1 0 0"/>
      <geom name="caster_front" class="caster" pos="0.045 0 0.006"/>
      <geom name="caster_back" class="caster" pos="-0.045 0 0.006"/>
      <!-- turret: transparent LED ring, camera tube -->
      <site name="omni_camera" pos="0 0 0.19" size="0.008" group="4"/>
      <site name="gripper" pos="0.068 0 0.04" size="0.005" group="4" rgba="0 1 0 0.6"/>
      <!-- IR sensors: 8 around the body (proximity and light direction), the first facing forward -->
      <site name="ir_00" class="ir" pos="0.0580 0.0000 0.04" zaxis="1.0000 0.0000 0"/>
      <site name="ir_01" class="ir" pos="0.0410 0.0410 0.04" zaxis="0.7071 0.7071 0"/>
      <site name="ir_02" class="ir" pos="0.0000 0.0580 0.04" zaxis="0.0000 1.0000 0"/>
      <site name="ir_03" class="ir" pos="-0.0410 0.0410 0.04" zaxis="-0.7071 0.7071 0"/>
      <site name="ir_04" class="ir" pos="-0.0580 0.0000 0.04" zaxis="-1.0000 0.0000 0"/>
      <site name="ir_05" class="ir" pos="-0.0410 -0.0410 0.04" zaxis="-0.7071 -0.7071 0"/>
      <site name="ir_06" class="ir" pos="-0.0000 -0.0580 0.04" zaxis="-0.0000 -1.0000 0"/>
      <site name="ir_07" class="ir" pos="0.0410 -0.0410 0.04" zaxis="0.7071 -0.7071 0"/>
      <!-- ground sensors under the body -->
      <site name="ground_0" class="ground" pos="0.0212 0.0212 0.005"/>
      <site name="ground_1" class="ground" pos="-0.0212 0.0212 0.005"/>
      <site name="ground_2" class="ground" pos="-0.0212 -0.0212 0.005"/>
      <site name="ground_3" class="ground" pos="0.0212 -0.0212 0.005"/>
      <!-- The shell: every visual geom but the chassis, in a massless child body without a joint.
           It renders and moves with the robot, but MuJoCo's broadphase skips a body with no
           colliding geom: this halves the cost of a physics step (see README.md). -->
      <body name="shell">
        <geom name="track_left_visual" class="visual" type="box" size="0.045 0.008 0.018" pos="0 0.035 0.02"
          rgba="0.1 0.1 0.1 1"/>
        <geom name="track_right_visual" class="visual" type="box" size="0.045 0.008 0.018" pos="0 -0.035 0.02"
          rgba="0.1 0.1 0.1 1"/>
        <geom name="wheel_left_visual" class="visual" type="cylinder" size="0.02 0.004" pos="0 0.047 0.02"
          zaxis="0 1 0" rgba="0.2 0.2 0.2 1"/>
        <geom name="wheel_right_visual" class="visual" type="cylinder" size="0.02 0.004" pos="0 -0.047 0.02"
          zaxis="0 1 0" rgba="0.2 0.2 0.2 1"/>
        <geom name="turret" class="visual" type="cylinder" size="0.06 0.008" pos="0 0 0.108" rgba="0.9 0.9 0.9 0.3"/>
        <geom name="led_00" class="led" pos="0.0545 0.0226 0.108"/>
        <geom name="led_01" class="led" pos="0.0226 0.0545 0.108"/>
        <geom name="led_02" class="led" pos="-0.0226 0.0545 0.108"/>
        <geom name="led_03" class="led" pos="-0.0545 0.0226 0.108"/>
        <geom name="led_04" class="led" pos="-0.0545 -0.0226 0.108"/>
        <geom name="led_05" class="led" pos="-0.0226 -0.0545 0.108"/>
        <geom name="led_06" class="led" pos="0.0226 -0.0545 0.108"/>
        <geom name="led_07" class="led" pos="0.0545 -0.0226 0.108"/>
        <geom name="camera_tube" class="visual" type="cylinder" size="0.02 0.037" pos="0 0 0.153" rgba="0.8 0.9 1 0.3"/>
        <geom name="gripper_jaw_upper" class="visual" type="box" size="0.01 0.012 0.003" pos="0.068 0 0.048"
          rgba="0.8 0.1 0.1 1"/>
        <geom name="gripper_jaw_lower" class="visual" type="box" size="0.01 0.012 0.003" pos="0.068 0 0.030"
          rgba="0.8 0.1 0.1 1"/>
      </body>
    </body>
  </worldbody>

  <sensor>
    <rangefinder name="ir_00" site="ir_00" cutoff="0.15"/>
    <rangefinder name="ir_01" site="ir_01" cutoff="0.15"/>
    <rangefinder name="ir_02" site="ir_02" cutoff="0.15"/>
    <rangefinder name="ir_03" site="ir_03" cutoff="0.15"/>
    <rangefinder name="ir_04" site="ir_04" cutoff="0.15"/>
    <rangefinder name="ir_05" site="ir_05" cutoff="0.15"/>
    <rangefinder name="ir_06" site="ir_06" cutoff="0.15"/>
    <rangefinder name="ir_07" site="ir_07" cutoff="0.15"/>
  </sensor>
</mujoco>
