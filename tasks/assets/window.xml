<!-- window-open, window-close: a sash sliding along x (range 0..0.25) in a
     frame whose origin is the window base. The handle plate is the only
     collidable part; the sites are Meta-World's handle points. -->
<mujoco model="window">
  <include file="common/defaults.xml"/>
  <worldbody>
    <include file="common/arena.xml"/>
    <body name="window" pos="0 0.785 0.16">
      <geom class="visual" type="box" pos="0.125 0.02 0" size="0.26 0.012 0.13" rgba="0.5 0.5 0.55 1"/>
      <body name="sash">
        <joint name="window_slide" type="slide" axis="1 0 0" limited="true" range="0 0.25"
               damping="2"/>
        <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
        <geom class="visual" type="box" size="0.1 0.005 0.1" rgba="0.6 0.8 0.9 0.4"/>
        <geom class="visual" type="capsule" fromto="-0.015 0 0.03 -0.015 -0.09 0.03" size="0.006"/>
        <geom class="visual" type="capsule" fromto="-0.015 0 -0.03 -0.015 -0.09 -0.03" size="0.006"/>
        <geom name="handle" class="fixture" type="box" pos="-0.015 -0.095 0" size="0.01 0.03 0.03"/>
        <site name="handleOpenStart" pos="-0.04 -0.095 0"/>
        <site name="handleCloseStart" pos="0.01 -0.095 0"/>
      </body>
    </body>
    <site name="goal" pos="0.2 0.69 0.16" size="0.02" group="2" rgba="0 0.8 0 0.4"/>
  </worldbody>
  <include file="common/gripper_control.xml"/>
</mujoco>
