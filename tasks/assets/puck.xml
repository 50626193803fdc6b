<!-- pick-place, push, reach: a cylinder (radius 0.02, half-height 0.02,
     mass 0.75) on a free joint, and a visual goal marker. The task code
     places the object and goal on reset. -->
<mujoco model="puck">
  <include file="common/defaults.xml"/>
  <worldbody>
    <include file="common/arena.xml"/>
    <body name="obj" pos="0 0.6 0.02">
      <freejoint name="objjoint"/>
      <geom name="objGeom" class="object" type="cylinder" size="0.02 0.02" mass="0.75"/>
    </body>
    <site name="goal" pos="0 0.85 0.1" size="0.02" group="2" rgba="0 0.8 0 0.4"/>
  </worldbody>
  <include file="common/gripper_control.xml"/>
</mujoco>
