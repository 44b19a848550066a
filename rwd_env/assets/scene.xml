<!-- Floor walking: motor unit fixed in the world, the 7-link Remote Wire Drive, and the
     quadruped as the free end of that kinematic tree (no free joint: the tether's 7
     passive joints are the robot's only connection to the world). Joint i sits at the start of link i (joint 1 at the motor unit's outlet);
     link 7 is fixed to the torso's rear. Tether joint axes: z y y z z y z (yaw/pitch). Consecutive equal axes are the paper's
     "parallel" link type, perpendicular ones the "twisted" type. Links 174 mm [paper]. -->
<mujoco model="rwd_quadruped">
  <include file="defaults.xml"/>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.85 0.85 0.8" rgb2="0.7 0.7 0.65" width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="8 8"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.05" material="grid" contype="1" conaffinity="1" friction="0.8 0.02 0.001"/>
    <body name="motor_unit" pos="-0.978063 -0.146416 0.212">
      <geom name="motor_unit_box" type="box" size="0.08 0.12 0.1" pos="-0.08 0 -0.112" contype="0" conaffinity="0" rgba="0.55 0.35 0.2 1"/>
      <body name="rwd_link_1">
        <joint name="rwd_joint_1" class="rwd_yaw"/>
        <geom name="rwd_link_1" class="rwd_link"/>
        <body name="rwd_link_2" pos="0.174 0 0">
          <joint name="rwd_joint_2" class="rwd_pitch"/>
          <geom name="rwd_link_2" class="rwd_link"/>
          <body name="rwd_link_3" pos="0.174 0 0">
            <joint name="rwd_joint_3" class="rwd_pitch"/>
            <geom name="rwd_link_3" class="rwd_link"/>
            <body name="rwd_link_4" pos="0.174 0 0">
              <joint name="rwd_joint_4" class="rwd_yaw"/>
              <geom name="rwd_link_4" class="rwd_link"/>
              <body name="rwd_link_5" pos="0.174 0 0">
                <joint name="rwd_joint_5" class="rwd_yaw"/>
                <geom name="rwd_link_5" class="rwd_link"/>
                <body name="rwd_link_6" pos="0.174 0 0">
                  <joint name="rwd_joint_6" class="rwd_pitch"/>
                  <geom name="rwd_link_6" class="rwd_link"/>
                  <body name="rwd_link_7" pos="0.174 0 0">
                    <joint name="rwd_joint_7" class="rwd_yaw"/>
                    <geom name="rwd_link_7" class="rwd_link"/>
                    <body name="torso" pos="0.334 0 0">
                      <!-- the sun follows the robot, so its shadow map (shadowclip x extent wide) stays on it -->
      <light name="sun" mode="trackcom" pos="0 0 3" dir="0 0 -1" directional="true"/>
      <camera name="track" mode="trackcom" pos="0.3 -0.9 0.35" xyaxes="0.95 0.3 0 -0.1 0.3 0.95"/>
                      <include file="robot_torso.xml"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <include file="wires.xml"/>
  <keyframe>
    <!-- legs in the gait pose at t = 0 (rwd_env.model.home_qpos); tether in an S-curve with
         0.40 m of slack so the robot can walk forward -->
    <key name="home" qpos="1 0 0 -1 -1 0 1 2.07949317 1.26610367 2.22050683 2.11082197 2.22050683 2.1712564 2.07949317 1.26610367"/>
  </keyframe>
</mujoco>
