<!-- Shared options and defaults. Numbers that PhysicsParams owns are overwritten by
     rwd_env.model after compile; the values here are the nominal ones. -->
<mujoco>
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0025" iterations="20" tolerance="1e-6" integrator="implicitfast" cone="pyramidal"/>
  <size memory="4M"/>
  <visual>
    <global offwidth="1280" offheight="960"/>
    <!-- the sun's shadow map spans shadowclip x the model extent (about 2 m, the tether
         included); at the default 1.0 its texels were coarse enough to speckle the floor
         with shadow acne far from the robot (seen in offscreen frames); 0.3 keeps the
         robot's own shadow and leaves the floor clean -->
    <map shadowclip="0.3"/>
  </visual>
  <default>
    <default class="collide">
      <geom contype="2" conaffinity="1" condim="3" friction="0.8 0.02 0.001"/>
    </default>
    <default class="shoulder">
      <joint type="hinge" axis="0 1 0" range="0.8 3.4" damping="0.02" armature="0.0001"/>
    </default>
    <default class="elbow">
      <joint type="hinge" axis="0 -1 0" range="0.1 3.0" damping="0.02" armature="0.0001"/>
    </default>
    <default class="thigh">
      <geom type="capsule" fromto="0 0 0 0.125 0 0" size="0.008" mass="0.06" contype="0" conaffinity="0" rgba="0.2 0.5 0.2 1"/>
    </default>
    <default class="shank">
      <geom type="capsule" fromto="0 0 0 0.125 0 0" size="0.006" mass="0.028" contype="0" conaffinity="0" rgba="0.2 0.4 0.2 1"/>
    </default>
    <default class="foot">
      <geom type="sphere" pos="0.125 0 0" size="0.012" mass="0.012" contype="2" conaffinity="1" condim="3" friction="0.8 0.02 0.001" rgba="0.1 0.1 0.1 1"/>
    </default>
    <default class="foot_site">
      <site type="sphere" pos="0.125 0 0" size="0.0125"/>
    </default>
    <default class="rwd_link">
      <geom type="capsule" fromto="0.02 0 0 0.154 0 0" size="0.012" mass="0.08" contype="2" conaffinity="1" condim="3" friction="0.4 0.02 0.001" rgba="0.7 0.8 0.9 0.6"/>
    </default>
    <default class="rwd_yaw">
      <joint type="hinge" axis="0 0 1" range="-1.2 1.2" damping="0.05" frictionloss="0.02" armature="0.0002"/>
    </default>
    <default class="rwd_pitch">
      <joint type="hinge" axis="0 1 0" range="-1.2 1.2" damping="0.05" frictionloss="0.02" armature="0.0002"/>
    </default>
  </default>
</mujoco>
