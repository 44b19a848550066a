<!-- Contents of the quadruped's torso body: included inside <body name="torso">.
     Frame: x forward, y left, z up, origin at the height of the shoulder axes.
     Joint convention (rwd_env.kinematics): shoulder = rotation about +y, 0 = thigh
     pointing forward; elbow = rotation about -y, 0 = straight leg. Links 125 mm [paper].
     Masses here are nominal; rwd_env.model writes PhysicsParams masses after compile. -->
<mujoco>
  <geom name="torso_box" type="box" size="0.16 0.06 0.025" mass="0.6" class="collide" rgba="0.3 0.7 0.3 1"/>
  <site name="torso_imu" pos="0 0 0" size="0.01"/>
  <body name="front_left_thigh" pos="0.12 0.085 0">
    <joint name="front_left_shoulder" class="shoulder"/>
    <geom class="thigh"/>
    <body name="front_left_shank" pos="0.125 0 0">
      <joint name="front_left_elbow" class="elbow"/>
      <geom class="shank"/>
      <geom name="front_left_foot" class="foot"/>
      <site name="front_left_foot" class="foot_site"/>
    </body>
  </body>
  <body name="back_left_thigh" pos="-0.12 0.085 0">
    <joint name="back_left_shoulder" class="shoulder"/>
    <geom class="thigh"/>
    <body name="back_left_shank" pos="0.125 0 0">
      <joint name="back_left_elbow" class="elbow"/>
      <geom class="shank"/>
      <geom name="back_left_foot" class="foot"/>
      <site name="back_left_foot" class="foot_site"/>
    </body>
  </body>
  <body name="front_right_thigh" pos="0.12 -0.085 0">
    <joint name="front_right_shoulder" class="shoulder"/>
    <geom class="thigh"/>
    <body name="front_right_shank" pos="0.125 0 0">
      <joint name="front_right_elbow" class="elbow"/>
      <geom class="shank"/>
      <geom name="front_right_foot" class="foot"/>
      <site name="front_right_foot" class="foot_site"/>
    </body>
  </body>
  <body name="back_right_thigh" pos="-0.12 -0.085 0">
    <joint name="back_right_shoulder" class="shoulder"/>
    <geom class="thigh"/>
    <body name="back_right_shank" pos="0.125 0 0">
      <joint name="back_right_elbow" class="elbow"/>
      <geom class="shank"/>
      <geom name="back_right_foot" class="foot"/>
      <site name="back_right_foot" class="foot_site"/>
    </body>
  </body>
</mujoco>
