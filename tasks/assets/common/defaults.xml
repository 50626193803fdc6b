<!-- Shared physics options and default classes of the mtqwale task scenes.
     Contact bits: 1 table, 2 gripper, 4 free object, 8 fixture (handles,
     buttons). Only table-gripper, table-object, gripper-object and
     gripper-fixture pairs can collide. -->
<mujoco>
  <compiler angle="radian" inertiafromgeom="auto"/>
  <option timestep="0.0025" solver="Newton" cone="elliptic" iterations="50"
          tolerance="1e-10" integrator="Euler"/>
  <size nconmax="100" njmax="600"/>
  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>
  <default>
    <geom contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.7 1"/>
    <site group="3" size="0.005" rgba="1 0 0 1"/>
    <default class="table">
      <geom contype="1" conaffinity="6" group="0" friction="1 0.005 0.0001"
            rgba="0.55 0.45 0.35 1"/>
    </default>
    <default class="gripper">
      <geom contype="2" conaffinity="13" group="0" friction="1 0.005 0.0001"
            rgba="0.2 0.2 0.25 1"/>
    </default>
    <!-- The finger pads: Meta-World's pad contact (condim 4, friction 2,
         solimp 0.95 0.99 0.01, solref 0.01 1). -->
    <default class="pad">
      <geom contype="2" conaffinity="13" group="0" condim="4" friction="2 0.1 0.002"
            solimp="0.95 0.99 0.01" solref="0.01 1" rgba="0.2 0.2 0.25 1"/>
    </default>
    <default class="object">
      <geom contype="4" conaffinity="3" group="0" friction="1 0.1 0.002"
            rgba="0.8 0.2 0.2 1"/>
    </default>
    <default class="fixture">
      <geom contype="8" conaffinity="2" group="0" friction="1 0.005 0.0001"
            rgba="0.15 0.4 0.8 1"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" mass="0"/>
    </default>
  </default>
</mujoco>
