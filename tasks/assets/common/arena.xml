<!-- Table (plane at z = 0) and the floating two-finger gripper. The hand body
     is welded to the mocap body "mocap" (see common/gripper_control.xml); the
     fingers close along world y. TCP = midpoint of the fingertip sites, 4.5 cm
     below the hand body. Each pad is a 6 mm plate on the inboard side of its
     claw, its site (which the caging rewards read) at the plate's centre, as
     Meta-World's pad bodies are: open, 0.047 m from the hand (inside the
     caging band 0.015-0.05); on a 0.02 m puck, about 0.023 m; closed empty,
     0.012 m (below the band). -->
<mujoco>
  <light pos="0 0.6 2.5" dir="0 0 -1" directional="true"/>
  <geom name="table" class="table" type="plane" pos="0 0.65 0" size="0.7 0.5 0.02"/>
  <body name="mocap" mocap="true" pos="0 0.6 0.2">
    <site name="mocap" size="0.004" rgba="0 0 1 0.5"/>
  </body>
  <body name="hand" pos="0 0.6 0.2">
    <freejoint name="hand_free"/>
    <inertial pos="0 0 0" mass="1" diaginertia="0.002 0.002 0.002"/>
    <geom name="palm" class="gripper" type="box" size="0.01 0.065 0.01"/>
    <geom class="visual" type="cylinder" pos="0 0 0.05" size="0.025 0.04"/>
    <!-- right finger: -y side, slides +y to close -->
    <body name="rightclaw" pos="0 -0.05 0">
      <inertial pos="0 -0.005 -0.03" mass="0.1" diaginertia="1e-5 1e-5 1e-5"/>
      <joint name="r_close" type="slide" axis="0 1 0" limited="true" range="0 0.035"
             armature="100" damping="1000"/>
      <geom name="rightpad_geom" class="pad" type="box" pos="0 0.003 -0.0315"
            size="0.01 0.003 0.0205"/>
      <site name="rightEndEffector" pos="0 0 -0.045"/>
      <site name="rightpad" pos="0 0.003 -0.045"/>
    </body>
    <!-- left finger: +y side, slides -y to close -->
    <body name="leftclaw" pos="0 0.05 0">
      <inertial pos="0 0.005 -0.03" mass="0.1" diaginertia="1e-5 1e-5 1e-5"/>
      <joint name="l_close" type="slide" axis="0 1 0" limited="true" range="-0.035 0"
             armature="100" damping="1000"/>
      <geom name="leftpad_geom" class="pad" type="box" pos="0 -0.003 -0.0315"
            size="0.01 0.003 0.0205"/>
      <site name="leftEndEffector" pos="0 0 -0.045"/>
      <site name="leftpad" pos="0 -0.003 -0.045"/>
    </body>
  </body>
</mujoco>
