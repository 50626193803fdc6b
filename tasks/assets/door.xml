<!-- door-open: a safe (visual walls, open towards -y) whose door swings on a
     hinge at its left edge (axis z, range -2..0 rad, negative = open towards
     the robot), as Meta-World v2's doorlockB: the hinge 0.185 m left of and
     0.1 m in front of the safe's centre, the handle a bar along x 0.12 m in
     front of the door on a stem. The door, the stem and the bar collide with
     the gripper; the site "handle" is the bar's centre. -->
<mujoco model="door">
  <include file="common/defaults.xml"/>
  <worldbody>
    <include file="common/arena.xml"/>
    <body name="door" pos="0 0.9 0.15">
      <inertial pos="0 0 0" mass="10" diaginertia="0.1 0.1 0.1"/>
      <geom class="visual" type="box" pos="-0.204 0 0" size="0.016 0.106 0.15" rgba="0.3 0.32 0.35 1"/>
      <geom class="visual" type="box" pos="0.204 0 0" size="0.016 0.106 0.15" rgba="0.3 0.32 0.35 1"/>
      <geom class="visual" type="box" pos="0 0 0.138" size="0.188 0.106 0.012" rgba="0.3 0.32 0.35 1"/>
      <geom class="visual" type="box" pos="0 0 -0.138" size="0.189 0.106 0.012" rgba="0.3 0.32 0.35 1"/>
      <geom class="visual" type="box" pos="0 0.094 0" size="0.188 0.012 0.126" rgba="0.3 0.32 0.35 1"/>
      <body name="door_link" pos="-0.185 -0.1 0">
        <joint name="doorjoint" type="hinge" axis="0 0 1" limited="true" range="-2 0" damping="2"
               armature="0.001" frictionloss="0.2" solreflimit="0.005 1" solimplimit="0.99 0.999 0.001"/>
        <geom name="door_panel" class="fixture" type="box" pos="0.185 0 0" size="0.18 0.01 0.123" solimp="0.99 0.99 0.01" solref="0.01 1"
              rgba="0.35 0.37 0.4 1"/>
        <geom name="handle_stem" class="fixture" type="cylinder" fromto="0.325 -0.01 0 0.325 -0.12 0"
              size="0.013" rgba="0.75 0.75 0.75 1"/>
        <geom name="handle" class="fixture" type="capsule" fromto="0.315 -0.12 0 0.445 -0.12 0"
              size="0.02" rgba="0.75 0.75 0.75 1"/>
        <site name="handle" pos="0.38 -0.12 0"/>
      </body>
    </body>
    <site name="goal" pos="-0.3 0.45 0.15" size="0.02" group="2" rgba="0 0.8 0 0.4"/>
  </worldbody>
  <include file="common/gripper_control.xml"/>
</mujoco>
