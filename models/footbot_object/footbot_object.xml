<!-- Grippable object (footbot_object). Dimensions and sources: README.md. -->
<mujoco model="footbot_object">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="footbot_object">
      <default class="collision">
        <!-- touches the floor (bit 1) and bodies (bit 2) -->
        <geom group="3" contype="2" conaffinity="3" condim="3" friction="0.6 0.005 0.0001"/>
      </default>
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0"/>
      </default>
    </default>
  </default>
  <worldbody>
    <!-- Frame origin on the floor under the centre. -->
    <body name="footbot_object" childclass="footbot_object">
      <freejoint name="root"/>
      <geom name="body" class="collision" type="cylinder" size="0.04 0.06" pos="0 0 0.06" mass="0.2" rgba="0.2 0.4 1.0 1"/>
      <geom name="body_visual" class="visual" type="cylinder" size="0.0398 0.06" pos="0 0 0.06" rgba="0.2 0.4 1.0 1"/>
      <!-- grip ring: a dark band on the body, no wider than it (IR rays see visual geoms too) -->
      <geom name="ring" class="visual" type="cylinder" size="0.04 0.006" pos="0 0 0.06" rgba="0.2 0.2 0.2 1"/>
      <!-- colour mark seen by the omnidirectional camera -->
      <site name="mark" pos="0 0 0.12" size="0.01" group="4" rgba="0.2 0.4 1.0 1"/>
    </body>
  </worldbody>
</mujoco>
