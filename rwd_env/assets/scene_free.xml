<!-- The quadruped alone on a free joint, without the tether: for benchmarks and studies
     of the tether's effect. Same robot and wires as scene.xml. -->
<mujoco model="rwd_quadruped_free">
  <include file="defaults.xml"/>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.05" rgba="0.8 0.8 0.75 1" contype="1" conaffinity="1" friction="0.8 0.02 0.001"/>
    <body name="torso" pos="0 0 0.212">
      <freejoint name="root"/>
      <!-- the sun follows the robot, so its shadow map (shadowclip x extent wide) stays on it -->
      <light name="sun" mode="trackcom" pos="0 0 3" dir="0 0 -1" directional="true"/>
      <camera name="track" mode="trackcom" pos="0.3 -0.9 0.35" xyaxes="0.95 0.3 0 -0.1 0.3 0.95"/>
      <include file="robot_torso.xml"/>
    </body>
  </worldbody>
  <include file="wires.xml"/>
  <keyframe>
    <!-- legs in the gait pose at t = 0 (rwd_env.model.home_qpos) -->
    <key name="home" qpos="0 0 0.212 1 0 0 0 2.07949317 1.26610367 2.22050683 2.11082197 2.22050683 2.1712564 2.07949317 1.26610367"/>
  </keyframe>
</mujoco>
