<!-- A three-joint arm that exists only in MJCF (tests/test_mujoco_plant.py): a yaw joint,
     two pitch joints, capsule links with explicit inertials. -->
<mujoco model="arm3">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option gravity="0 0 -9.81"/>
  <worldbody>
    <body name="base_link" pos="0 0 0.1">
      <joint name="yaw" type="hinge" axis="0 0 1" damping="0.01"/>
      <inertial pos="0 0 0.05" mass="1.5" diaginertia="0.004 0.004 0.002"/>
      <geom type="cylinder" size="0.04 0.05" pos="0 0 0.05"/>
      <body name="upper_arm" pos="0 0 0.1">
        <joint name="shoulder" type="hinge" axis="0 1 0" damping="0.01"/>
        <inertial pos="0.15 0 0" mass="1.0" diaginertia="0.0004 0.008 0.008"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/>
        <body name="forearm" pos="0.3 0 0">
          <joint name="elbow" type="hinge" axis="0 1 0" damping="0.01"/>
          <inertial pos="0.125 0 0" mass="0.6" diaginertia="0.0002 0.0035 0.0035"/>
          <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.025"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
