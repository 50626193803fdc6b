<!-- pick-place, push, reach: a cylinder (radius 0.02, half-height 0.02,
     mass 0.75, Meta-World's inertia and contact) on a free joint, and a visual goal marker. The task code
     places the object and goal on reset. -->
<mujoco model="puck">
  <include file="common/defaults.xml"/>
  <worldbody>
    <include file="common/arena.xml"/>
    <body name="obj" pos="0 0.6 0.02">
      <freejoint name="objjoint"/>
      <!-- Meta-World's puck: its inertia and its stiff contact (solimp, solref,
           condim 4), which keeps the closing fingers from squeezing into it. -->
      <inertial pos="0 0 0" mass="0.75" diaginertia="8.8e-4 8.8e-4 8.8e-4"/>
      <geom name="objGeom" class="object" type="cylinder" size="0.02 0.02" condim="4"
            solimp="0.99 0.99 0.01" solref="0.01 1"/>
    </body>
    <site name="goal" pos="0 0.85 0.1" size="0.02" group="2" rgba="0 0.8 0 0.4"/>
  </worldbody>
  <include file="common/gripper_control.xml"/>
</mujoco>
