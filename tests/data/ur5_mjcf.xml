<!-- The UR5 of example-robot-data's ur5_robot.urdf, written as MuJoCo MJCF the way the MuJoCo
     Menagerie writes its arms: default classes and childclass, angles in degrees (MJCF's default
     unit), euler frames, capsule geoms and a tool site. Its kinematics equal the URDF's, which the
     tests use as the oracle of the MJCF path. -->
<mujoco model="ur5_mjcf">
  <compiler autolimits="true"/>
  <default>
    <default class="ur5">
      <joint axis="0 1 0" range="-360 360" damping="1"/>
      <default class="visual">
        <geom type="capsule" contype="0" conaffinity="0" group="2" rgba="0.5 0.7 0.8 1"/>
      </default>
      <default class="collision">
        <geom type="capsule" group="3"/>
      </default>
      <default class="elbow">
        <joint range="-180 180"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="base_link" childclass="ur5">
      <geom class="visual" fromto="0 0 0 0 0 0.08" size="0.06"/>
      <body name="shoulder_link" pos="0 0 0.089159">
        <joint name="shoulder_pan_joint" axis="0 0 1"/>
        <geom class="collision" fromto="0 0 -0.05 0 0 0.05" size="0.06"/>
        <body name="upper_arm_link" pos="0 0.13585 0" euler="0 90 0">
          <joint name="shoulder_lift_joint"/>
          <geom class="visual" fromto="0 0 0 0 0 0.425" size="0.05"/>
          <body name="forearm_link" pos="0 -0.1197 0.425">
            <joint name="elbow_joint" class="elbow"/>
            <geom class="visual" fromto="0 0 0 0 0 0.39225" size="0.04"/>
            <body name="wrist_1_link" pos="0 0 0.39225" euler="0 90 0">
              <joint name="wrist_1_joint"/>
              <geom class="collision" fromto="0 0 0 0 0.093 0" size="0.04"/>
              <body name="wrist_2_link" pos="0 0.093 0">
                <joint name="wrist_2_joint" axis="0 0 1"/>
                <geom class="collision" fromto="0 0 0 0 0 0.09465" size="0.04"/>
                <body name="wrist_3_link" pos="0 0 0.09465">
                  <joint name="wrist_3_joint"/>
                  <geom class="visual" fromto="0 0 0 0 0.0823 0" size="0.035"/>
                  <site name="tool0" pos="0 0.0823 0" euler="-90 0 0"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="shoulder_pan" joint="shoulder_pan_joint"/>
  </actuator>
  <keyframe>
    <key name="home" qpos="0 -1.5708 1.5708 -1.5708 -1.5708 0"/>
  </keyframe>
</mujoco>
