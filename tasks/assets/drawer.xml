<!-- drawer-open, drawer-close: a drawer sliding along y (range -0.21..0,
     negative = open) in a housing whose origin is the drawer base on the
     table. The handle bar is the only collidable part. -->
<mujoco model="drawer">
  <include file="common/defaults.xml"/>
  <worldbody>
    <include file="common/arena.xml"/>
    <body name="drawer_base" pos="0 0.9 0">
      <geom class="visual" type="box" pos="0 0 0.08" size="0.12 0.15 0.08" rgba="0.5 0.4 0.3 0.5"/>
      <body name="drawer">
        <joint name="drawer_slide" type="slide" axis="0 1 0" limited="true" range="-0.21 0" frictionloss="5"
               damping="2"/>
        <inertial pos="0 0 0.05" mass="1" diaginertia="0.01 0.01 0.01"/>
        <geom class="visual" type="box" pos="0 -0.005 0.06" size="0.1 0.145 0.05" rgba="0.7 0.55 0.4 1"/>
        <geom class="visual" type="capsule" fromto="-0.05 -0.15 0.09 -0.05 -0.17 0.09" size="0.006"/>
        <geom class="visual" type="capsule" fromto="0.05 -0.15 0.09 0.05 -0.17 0.09" size="0.006"/>
        <geom name="handle" class="fixture" type="capsule" fromto="-0.06 -0.17 0.09 0.06 -0.17 0.09"
              size="0.01"/>
        <site name="handleStart" pos="0 -0.17 0.09"/>
      </body>
    </body>
    <site name="goal" pos="0 0.54 0.09" size="0.02" group="2" rgba="0 0.8 0 0.4"/>
  </worldbody>
  <include file="common/gripper_control.xml"/>
</mujoco>
