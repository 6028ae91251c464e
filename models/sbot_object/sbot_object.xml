<!-- Grippable object (sbot_object). Dimensions and sources: README.md. -->
<mujoco model="sbot_object">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="sbot_object">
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
    <body name="sbot_object" childclass="sbot_object">
      <freejoint name="root"/>
      <geom name="body" class="collision" type="cylinder" size="0.03 0.03" pos="0 0 0.03" mass="0.05" rgba="1.0 0.6 0.1 1"/>
      <geom name="body_visual" class="visual" type="cylinder" size="0.0298 0.03" pos="0 0 0.03" rgba="1.0 0.6 0.1 1"/>
      <!-- grip ring: a dark band on the body, no wider than it (IR rays see visual geoms too) -->
      <geom name="ring" class="visual" type="cylinder" size="0.03 0.006" pos="0 0 0.03" rgba="0.2 0.2 0.2 1"/>
      <!-- colour mark seen by the omnidirectional camera -->
      <site name="mark" pos="0 0 0.06" size="0.01" group="4" rgba="1.0 0.6 0.1 1"/>
    </body>
  </worldbody>
</mujoco>
