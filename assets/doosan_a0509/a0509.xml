<mujoco model="doosan_a0509">
  <!--
    Doosan Robotics A0509 (5 kg payload, 900 mm reach), written for SoleDeburr.
    Every number is derived in README.md beside this file.
    Kinematics: URDF joint origins with exact pi/2 and d1 = 0.1555 m.
    Collision: primitives (group 3); visual: generated primitives (group 2).
  -->
  <compiler angle="radian" autolimits="true"/>

  <option integrator="implicitfast" timestep="0.002"/>

  <default>
    <default class="a0509">
      <joint axis="0 0 1" damping="0" frictionloss="0"/>
      <position inheritrange="1"/>
      <default class="visual">
        <geom type="cylinder" contype="0" conaffinity="0" group="2" density="0" material="white"/>
        <default class="visual_dark">
          <geom material="graphite"/>
        </default>
      </default>
      <default class="collision">
        <geom group="3" contype="1" conaffinity="1" density="0" rgba="0.9 0.4 0.2 0.4"/>
      </default>
      <!-- J1-J3: rotor inertia 1.439e-4 kg m^2 x gear ratio 101^2 (DRCF <motor>). -->
      <default class="size_large">
        <joint armature="1.468" actuatorfrcrange="-194 194"/>
        <position kp="500000" kv="2800" forcerange="-194 194"/>
      </default>
      <!-- J3 effort limit 163 N m (URDF). -->
      <default class="size_elbow">
        <joint armature="1.468" actuatorfrcrange="-163 163"/>
        <position kp="200000" kv="1300" forcerange="-163 163"/>
      </default>
      <!-- J4-J6: rotor inertia 6.38e-5 kg m^2 x 101^2; effort limit 50 N m (URDF). -->
      <default class="size_small">
        <joint armature="0.651" actuatorfrcrange="-50 50"/>
        <position kp="20000" kv="230" forcerange="-50 50"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="white" rgba="0.93 0.93 0.92 1" specular="0.3" shininess="0.4"/>
    <material name="graphite" rgba="0.22 0.23 0.25 1" specular="0.3" shininess="0.3"/>
    <material name="flange_steel" rgba="0.6 0.62 0.64 1" specular="0.6" shininess="0.6"/>
  </asset>

  <worldbody>
    <body name="base" childclass="a0509">
      <geom class="visual" size="0.091 0.04725" pos="0 0 0.04725"/>
      <geom class="visual_dark" size="0.0925 0.004" pos="0 0 0.0895"/>
      <geom class="collision" type="cylinder" size="0.091 0.04725" pos="0 0 0.04725"/>
      <body name="link_1" pos="0 0 0.1555">
        <inertial pos="-6.9e-05 0.024423 -0.007375" mass="3.715"
          fullinertia="0.01899 0.013731 0.01686 7.8574e-07 1.865e-05 -0.00072828"/>
        <joint name="joint_1" class="size_large" range="-6.2832 6.2832"/>
        <geom class="visual" size="0.061 0.085" pos="0 0 0.024"/>
        <geom class="visual_dark" size="0.0615 0.004" pos="0 0 -0.056"/>
        <geom class="collision" type="cylinder" size="0.06 0.07" pos="0 0 0.02"/>
        <body name="link_2" quat="0.5 -0.5 -0.5 -0.5">
          <inertial pos="0.20449 0 0.13271" mass="6.837"
            fullinertia="0.019399 0.25627 0.25442 0.00010317 4.2985e-06 5.1674e-06"/>
          <joint name="joint_2" class="size_large" range="-6.2832 6.2832"/>
          <geom class="visual" size="0.061 0.085" pos="0 0 0.165"/>
          <geom class="visual_dark" size="0.0615 0.004" pos="0 0 0.2505"/>
          <geom class="visual" type="capsule" size="0.048" fromto="0.06 0 0.14 0.35 0 0.14"/>
          <geom class="visual" size="0.058 0.085" pos="0.409 0 0.165"/>
          <geom class="collision" type="cylinder" size="0.06 0.08" pos="0 0 0.165"/>
          <geom class="collision" type="capsule" size="0.05" fromto="0.07 0 0.14 0.34 0 0.14"/>
          <geom class="collision" type="cylinder" size="0.058 0.08" pos="0.409 0 0.165"/>
          <body name="link_3" pos="0.409 0 0" quat="0.7071067811865476 0 0 0.7071067811865476">
            <inertial pos="7.1e-05 -0.005123 0.033009" mass="2.769"
              fullinertia="0.012526 0.013868 0.0088186 -7.1869e-06 1.3345e-05 -0.00047287"/>
            <joint name="joint_3" class="size_elbow" range="-2.7925 2.7925"/>
            <geom class="visual" size="0.0585 0.06" pos="0 0 0.018"/>
            <geom class="visual_dark" size="0.059 0.004" pos="0 0 -0.045"/>
            <geom class="collision" type="cylinder" size="0.058 0.06" pos="0 0 0.018"/>
            <body name="link_4" pos="0 -0.367 0" quat="0.7071067811865476 0.7071067811865476 0 0">
              <inertial pos="-8.6e-05 0.086348 -0.086031" mass="2.679"
                fullinertia="0.056068 0.047122 0.013329 2.2109e-05 1.4522e-05 -0.014997"/>
              <joint name="joint_4" class="size_small" range="-6.2832 6.2832"/>
              <geom class="visual" type="capsule" size="0.045" fromto="0 0.0 -0.29 0 0.165 -0.06"/>
              <geom class="visual" size="0.05 0.06" pos="0 0.11 0" quat="0.7071067811865476 0.7071067811865476 0 0"/>
              <geom class="collision" type="capsule" size="0.045" fromto="0 0.0 -0.29 0 0.165 -0.06"/>
              <geom class="collision" type="capsule" size="0.05" fromto="0 0.06 0 0 0.165 0"/>
              <body name="link_5" quat="0.7071067811865476 -0.7071067811865476 0 0">
                <inertial pos="9.1e-05 -0.006457 0.015434" mass="2.051"
                  fullinertia="0.0090788 0.0084721 0.010453 -5.3997e-06 8.3955e-06 -0.0001816"/>
                <joint name="joint_5" class="size_small" range="-6.2832 6.2832"/>
                <geom class="visual" size="0.0495 0.056" pos="0 0 0.006"/>
                <geom class="visual_dark" size="0.05 0.004" pos="0 0 -0.05"/>
                <geom class="collision" type="cylinder" size="0.048 0.055" pos="0 0 0.006"/>
                <body name="link_6" pos="0 -0.124 0" quat="0.7071067811865476 0.7071067811865476 0 0">
                  <inertial pos="-2.2e-05 -7e-06 -0.051746" mass="0.773"
                    fullinertia="0.0087483 0.0078566 0.0044452 7.9428e-06 1.7034e-06 9.6857e-06"/>
                  <joint name="joint_6" class="size_small" range="-6.2832 6.2832"/>
                  <geom class="visual" size="0.0434 0.028" pos="0 0 -0.038"/>
                  <geom class="visual" size="0.0315 0.005" pos="0 0 -0.005" material="flange_steel"/>
                  <geom class="collision" type="cylinder" size="0.0434 0.033" pos="0 0 -0.033"/>
                  <site name="attachment_site" pos="0 0 0" group="5"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- The base and link_1 meshes touch exactly at d1 = 0.1555 m. -->
    <exclude body1="base" body2="link_1"/>
  </contact>

  <actuator>
    <position name="joint_1" joint="joint_1" class="size_large"/>
    <position name="joint_2" joint="joint_2" class="size_large"/>
    <position name="joint_3" joint="joint_3" class="size_elbow"/>
    <position name="joint_4" joint="joint_4" class="size_small"/>
    <position name="joint_5" joint="joint_5" class="size_small"/>
    <position name="joint_6" joint="joint_6" class="size_small"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="1.611935330551 0.115880718055 1.383347651841 -0.000000000000 1.642364283694 -1.529657323039" ctrl="1.611935330551 0.115830997252 1.383251433227 0.000128470628 1.642359228878 -1.529657323039"/>
  </keyframe>
</mujoco>
