<!-- The sbot_object alone on a floor, for any MuJoCo viewer: python -m mujoco.viewer --mjcf=models/sbot_object/scene.xml -->
<mujoco model="sbot_object scene">
  <include file="sbot_object.xml"/>
  <option timestep="0.01" integrator="implicitfast"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3"/>
  </visual>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="2 2 0.05" rgba="0.85 0.85 0.85 1" contype="1" conaffinity="0"/>
  </worldbody>
</mujoco>
