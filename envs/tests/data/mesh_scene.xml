<!-- Test scene for the safe MuJoCo layer: a mesh cube on a free joint and an actuated pendulum. -->
<mujoco model="mesh_scene">
  <compiler angle="radian" meshdir="meshes"/>
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <asset>
    <mesh name="cube" file="cube.stl"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="box" pos="0 0 0.5">
      <freejoint name="box_free"/>
      <geom name="box_geom" type="mesh" mesh="cube" density="1000"/>
      <site name="box_site" pos="0 0 0.05"/>
    </body>
    <body name="arm" pos="0.5 0 0.5">
      <joint name="hinge" type="hinge" axis="0 1 0" damping="0.1"/>
      <geom name="arm_geom" type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="1"/>
      <site name="tip" pos="0.2 0 0"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="motor" joint="hinge" ctrlrange="-1 1" ctrllimited="true"/>
  </actuator>
</mujoco>
