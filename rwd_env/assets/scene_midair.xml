<!-- The paper's first experiment: the robot fixed to a frame, legs in the air. The torso
     is welded to the world 0.5 m above the floor; the virtual ground is 200 mm below the
     shoulder axes. -->
<mujoco model="rwd_quadruped_midair">
  <include file="defaults.xml"/>
  <worldbody>
    <light name="sun" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="5 5 0.05" rgba="0.8 0.8 0.75 1" contype="1" conaffinity="1"/>
    <body name="torso" pos="0 0 0.5">
      <camera name="track" pos="0 -0.9 0.0" xyaxes="1 0 0 0 0 1"/>
      <include file="robot_torso.xml"/>
    </body>
  </worldbody>
  <include file="wires.xml"/>
  <keyframe>
    <!-- legs in the gait pose at t = 0 (rwd_env.model.home_qpos) -->
    <key name="home" qpos="2.07949317 1.26610367 2.22050683 2.11082197 2.22050683 2.1712564 2.07949317 1.26610367"/>
  </keyframe>
</mujoco>
