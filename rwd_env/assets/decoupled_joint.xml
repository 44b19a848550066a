<!-- Decoupled-joint check (paper Fig. decoupled_joint vs Fig. rwd_nonsuitable).
     Top: one RWD stage, two synchronised hinges (each takes half the bend) with a pulley
     on each axis; the wire crosses between them, wrapping one pulley on each side, so the
     total wrap stays pi and the length cannot change. Bottom (z = -0.1): a naive joint
     with one pulley; its wire's wrap, and so its length, changes with the bend.
     Pulley radius 7.5 mm (D/d = 15 with a 1 mm wire [paper]), axes 16 mm apart (1 mm gap). -->
<mujoco model="decoupled_joint_check">
  <compiler angle="radian"/>
  <worldbody>
    <geom name="dj_pulley_1" type="cylinder" size="0.0075 0.004" rgba="0.6 0.6 0.9 1"/>
    <site name="dj_side_1" pos="0 0.02 0"/>
    <site name="dj_start" pos="-0.1 0.0075 0"/>
    <body name="dj_link">
      <joint name="dj_hinge_1" type="hinge" axis="0 0 1"/>
      <geom name="dj_pulley_2" type="cylinder" size="0.0075 0.004" pos="0.016 0 0" rgba="0.6 0.6 0.9 1"/>
      <site name="dj_side_2" pos="0.016 -0.02 0"/>
      <site name="dj_cross" pos="0.008 0 0"/>
      <body name="dj_out" pos="0.016 0 0">
        <joint name="dj_hinge_2" type="hinge" axis="0 0 1"/>
        <site name="dj_end" pos="0.1 -0.0075 0"/>
        <geom name="dj_out_link" type="capsule" fromto="0.01 0 0 0.1 0 0" size="0.003" mass="0.01"/>
      </body>
    </body>
    <geom name="naive_pulley" type="cylinder" size="0.0075 0.004" pos="0 0 -0.1" rgba="0.9 0.6 0.6 1"/>
    <site name="naive_side" pos="0 0.02 -0.1"/>
    <site name="naive_start" pos="-0.1 0.0075 -0.1"/>
    <body name="naive_link" pos="0 0 -0.1">
      <joint name="naive_hinge" type="hinge" axis="0 0 1"/>
      <site name="naive_end" pos="0.14 0.0075 0"/>
      <geom name="naive_link" type="capsule" fromto="0.01 0 0 0.14 0 0" size="0.003" mass="0.01"/>
    </body>
  </worldbody>
  <equality>
    <joint name="dj_sync" joint1="dj_hinge_2" joint2="dj_hinge_1" polycoef="0 1 0 0 0"/>
  </equality>
  <tendon>
    <spatial name="dj_wire" width="0.001">
      <site site="dj_start"/>
      <geom geom="dj_pulley_1" sidesite="dj_side_1"/>
      <site site="dj_cross"/>
      <geom geom="dj_pulley_2" sidesite="dj_side_2"/>
      <site site="dj_end"/>
    </spatial>
    <spatial name="naive_wire" width="0.001">
      <site site="naive_start"/>
      <geom geom="naive_pulley" sidesite="naive_side"/>
      <site site="naive_end"/>
    </spatial>
  </tendon>
</mujoco>
