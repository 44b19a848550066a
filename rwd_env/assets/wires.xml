<!-- The four drive wires (Type 2 drive: wire against an elastic antagonist).
     Per wire <w> in left_1, left_2, right_1, right_2 (_1 = first row of G, _2 = second):
       tendon <w>         leg-side path of the drive wire at the front leg: G^f row . q^f
       tendon <w>_back    coupling wire at the back leg:                   G^b row . q^b
       tendon <w>_spring  elastic antagonist on the front leg's pulleys (same path)
       equality <w>_branch  the wire branch unit: both legs see the same displacement
       actuator <w>       the drum (two XM430-W210 on one drum): tension-only position servo
     No Remote Wire Drive joint appears in any tendon: that is what a decoupled joint means.
     Coefficients are the paper's final design (Eq. 5) in m/rad; rwd_env.model rewrites
     them, the offsets (q0 and tying errors), stiffnesses and limits from PhysicsParams. -->
<mujoco>
  <tendon>
    <fixed name="left_1"><joint joint="front_left_shoulder" coef="0.035"/><joint joint="front_left_elbow" coef="0"/></fixed>
    <fixed name="left_2"><joint joint="front_left_shoulder" coef="0.0075"/><joint joint="front_left_elbow" coef="-0.035"/></fixed>
    <fixed name="right_1"><joint joint="front_right_shoulder" coef="0.035"/><joint joint="front_right_elbow" coef="0"/></fixed>
    <fixed name="right_2"><joint joint="front_right_shoulder" coef="0.0075"/><joint joint="front_right_elbow" coef="-0.035"/></fixed>
    <fixed name="left_1_back"><joint joint="back_left_shoulder" coef="-0.035"/><joint joint="back_left_elbow" coef="0"/></fixed>
    <fixed name="left_2_back"><joint joint="back_left_shoulder" coef="0.0075"/><joint joint="back_left_elbow" coef="0.035"/></fixed>
    <fixed name="right_1_back"><joint joint="back_right_shoulder" coef="-0.035"/><joint joint="back_right_elbow" coef="0"/></fixed>
    <fixed name="right_2_back"><joint joint="back_right_shoulder" coef="0.0075"/><joint joint="back_right_elbow" coef="0.035"/></fixed>
    <fixed name="left_1_spring" stiffness="400"><joint joint="front_left_shoulder" coef="0.035"/><joint joint="front_left_elbow" coef="0"/></fixed>
    <fixed name="left_2_spring" stiffness="400"><joint joint="front_left_shoulder" coef="0.0075"/><joint joint="front_left_elbow" coef="-0.035"/></fixed>
    <fixed name="right_1_spring" stiffness="400"><joint joint="front_right_shoulder" coef="0.035"/><joint joint="front_right_elbow" coef="0"/></fixed>
    <fixed name="right_2_spring" stiffness="400"><joint joint="front_right_shoulder" coef="0.0075"/><joint joint="front_right_elbow" coef="-0.035"/></fixed>
  </tendon>
  <equality>
    <tendon name="left_1_branch" tendon1="left_1" tendon2="left_1_back" polycoef="0 1 0 0 0" solref="0.004 1"/>
    <tendon name="left_2_branch" tendon1="left_2" tendon2="left_2_back" polycoef="0 1 0 0 0" solref="0.004 1"/>
    <tendon name="right_1_branch" tendon1="right_1" tendon2="right_1_back" polycoef="0 1 0 0 0" solref="0.004 1"/>
    <tendon name="right_2_branch" tendon1="right_2" tendon2="right_2_back" polycoef="0 1 0 0 0" solref="0.004 1"/>
  </equality>
  <actuator>
    <general name="left_1" tendon="left_1" gaintype="fixed" biastype="affine" gainprm="12000" biasprm="0 -12000 -40" forcerange="-200 0" ctrlrange="-0.2 0.2"/>
    <general name="left_2" tendon="left_2" gaintype="fixed" biastype="affine" gainprm="12000" biasprm="0 -12000 -40" forcerange="-200 0" ctrlrange="-0.2 0.2"/>
    <general name="right_1" tendon="right_1" gaintype="fixed" biastype="affine" gainprm="12000" biasprm="0 -12000 -40" forcerange="-200 0" ctrlrange="-0.2 0.2"/>
    <general name="right_2" tendon="right_2" gaintype="fixed" biastype="affine" gainprm="12000" biasprm="0 -12000 -40" forcerange="-200 0" ctrlrange="-0.2 0.2"/>
  </actuator>
  <sensor>
    <touch name="front_left_foot" site="front_left_foot"/>
    <touch name="back_left_foot" site="back_left_foot"/>
    <touch name="front_right_foot" site="front_right_foot"/>
    <touch name="back_right_foot" site="back_right_foot"/>
    <!-- contact with the floor, as MuJoCo's collision finds it ("found": how many contacts) -->
    <contact name="front_left_foot_floor" geom1="front_left_foot" geom2="floor" num="1" data="found"/>
    <contact name="back_left_foot_floor" geom1="back_left_foot" geom2="floor" num="1" data="found"/>
    <contact name="front_right_foot_floor" geom1="front_right_foot" geom2="floor" num="1" data="found"/>
    <contact name="back_right_foot_floor" geom1="back_right_foot" geom2="floor" num="1" data="found"/>
    <contact name="torso_floor" geom1="torso_box" geom2="floor" num="1" data="found"/>
    <!-- torso velocity at its centre of mass, world frame (privileged observation) -->
    <framelinvel name="torso_linvel" objtype="body" objname="torso"/>
    <frameangvel name="torso_angvel" objtype="body" objname="torso"/>
  </sensor>
</mujoco>
