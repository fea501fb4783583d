<!-- The planar four-bar of four_bar.urdf written as MuJoCo MJCF: its crank and its rocker are
     two top-level bodies, and an equality <connect> closes the loop. The bodies are placed in
     the closed configuration at a crank angle of 90 degrees, so the joints' zeros (MuJoCo's
     qpos0) are closed: crank 90 deg, coupler -58.593438824658975 deg from the crank, rocker
     109.7303358849137 deg. -->
<mujoco model="four_bar_mjcf">
  <worldbody>
    <body name="crank" euler="0 0 90">
      <joint name="crank_joint" axis="0 0 1" range="-360 360"/>
      <geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.01"/>
      <body name="coupler" pos="0.1 0 0" euler="0 0 -58.593438824658975">
        <joint name="coupler_joint" axis="0 0 1" range="-360 360"/>
        <geom type="capsule" fromto="0 0 0 0.35 0 0" size="0.01"/>
        <site name="coupler_tip" pos="0.35 0 0"/>
      </body>
    </body>
    <body name="rocker" pos="0.4 0 0" euler="0 0 109.7303358849137">
      <joint name="rocker_joint" axis="0 0 1" range="-360 360"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.01"/>
    </body>
  </worldbody>
  <equality>
    <connect name="loop" body1="coupler" body2="rocker" anchor="0.35 0 0"/>
  </equality>
  <keyframe>
    <key name="home" qpos="0 0 0"/>
  </keyframe>
</mujoco>
