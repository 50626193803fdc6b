<!-- peg-insert-side: a 24 cm peg (3 x 3 cm) lying on the table along x on a
     free joint, and a block with a 6 x 6 cm square hole through it along x at
     13 cm height, its mouth facing +x (Meta-World v2's peg_block turned by 90
     degrees, written here in the turned frame). Meta-World's peg: mass 0.1 and
     rotational inertia 1e5, so that it does not tip in a two-pad grasp.
     The block collides with the gripper and the peg. -->
<mujoco model="peg_insert">
  <include file="common/defaults.xml"/>
  <default>
    <!-- the block: solid to the gripper and the peg, with the stiff contact
         of the peg itself, so that the grasp slips before the peg sinks into
         the block -->
    <default class="block">
      <geom contype="8" conaffinity="6" group="0" condim="4" friction="1 0.005 0.0001"
            solimp="0.99 0.99 0.01" solref="0.01 1" rgba="0.6 0.45 0.3 1"/>
    </default>
  </default>
  <worldbody>
    <include file="common/arena.xml"/>
    <body name="peg" pos="0 0.6 0.02">
      <freejoint name="pegjoint"/>
      <inertial pos="0 0 0" mass="0.1" diaginertia="100000 100000 100000"/>
      <geom name="peg" class="object" type="box" size="0.12 0.015 0.015" condim="4"
            solimp="0.99 0.99 0.01" solref="0.01 1" rgba="0.3 1 0.3 1"/>
      <site name="pegHead" pos="-0.1 0 0"/>
      <site name="pegEnd" pos="0.1 0 0"/>
      <site name="pegGrasp" pos="0.03 0 0.01"/>
    </body>
    <body name="box" pos="-0.33 0.6 0">
      <geom class="block" type="box" pos="0 0 0.195" size="0.1 0.09 0.005"/>
      <geom class="block" type="box" pos="0 0 0.05" size="0.096 0.09 0.05"/>
      <geom class="block" type="box" pos="0 -0.06 0.13" size="0.096 0.03 0.03"/>
      <geom class="block" type="box" pos="0 0.06 0.13" size="0.096 0.03 0.03"/>
      <geom class="block" type="box" pos="0 0 0.175" size="0.096 0.09 0.015"/>
      <geom class="block" type="box" pos="0 0.095 0.1" size="0.1 0.005 0.1"/>
      <geom class="block" type="box" pos="0 -0.095 0.1" size="0.1 0.005 0.1"/>
      <site name="hole" pos="0.096 0 0.13"/>
    </body>
    <site name="goal" pos="-0.3 0.6 0.13" size="0.01" group="2" rgba="0 0.8 0 0.4"/>
  </worldbody>
  <include file="common/gripper_control.xml"/>
</mujoco>
