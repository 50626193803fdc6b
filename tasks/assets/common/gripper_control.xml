<!-- Weld of the hand to the mocap body and the two finger position actuators
     (Meta-World: kp 400, ctrlrange -1..1, ctrl = [a3, -a3]). -->
<mujoco>
  <equality>
    <weld name="mocap_weld" body1="mocap" body2="hand" solref="0.02 1"/>
  </equality>
  <actuator>
    <position name="r_close" joint="r_close" kp="400" ctrllimited="true" ctrlrange="-1 1"/>
    <position name="l_close" joint="l_close" kp="400" ctrllimited="true" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
