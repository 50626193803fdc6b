<!-- button-press-topdown: a box on the table (base origin at z 0.115) with a
     button sliding along world z (range -0.1..0). The button top at rest is
     0.193 above the base. The spring reference is raised so that the button
     rests at the top under gravity. -->
<mujoco model="button">
  <include file="common/defaults.xml"/>
  <worldbody>
    <include file="common/arena.xml"/>
    <body name="box" pos="0 0.85 0.115">
      <geom class="visual" type="box" pos="0 0 0.02" size="0.05 0.05 0.135" rgba="0.8 0.7 0.2 0.5"/>
      <body name="button" pos="0 0 0.193">
        <joint name="btnbox_joint" type="slide" axis="0 0 1" limited="true" range="-0.1 0"
               stiffness="0.5" springref="0.4" damping="1"/>
        <inertial pos="0 0 -0.01" mass="0.02" diaginertia="1e-5 1e-5 1e-5"/>
        <geom name="button_geom" class="fixture" type="box" pos="0 0 -0.01" size="0.03 0.03 0.01"
              rgba="0.8 0.1 0.1 1"/>
        <site name="buttonStart" pos="0 0 0"/>
      </body>
    </body>
    <site name="goal" pos="0 0.85 0.215" size="0.02" group="2" rgba="0 0.8 0 0.4"/>
  </worldbody>
  <include file="common/gripper_control.xml"/>
</mujoco>
