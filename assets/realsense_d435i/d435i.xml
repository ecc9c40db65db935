<mujoco model="realsense_d435i">
  <!--
    Intel RealSense D435i colour camera, 640x480, fx = fy = 615 px, principal
    point at the image centre. Body frame = OpenCV optical frame of the colour
    camera: x right, y down, z forward (optical axis). MuJoCo cameras look
    along their -z with y up, hence the camera's 180 deg turn about x.
    fovy = 2 atan(240 / 615) = 42.6425 deg. Derivation in README.md.
  -->
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="d435i">
      <geom type="box" contype="0" conaffinity="0" group="2"/>
    </default>
  </default>

  <asset>
    <material name="d435i_aluminium" rgba="0.18 0.18 0.2 1" specular="0.4"/>
    <material name="d435i_glass" rgba="0.02 0.02 0.03 1" specular="1"/>
    <material name="d435i_bracket" rgba="0.4 0.4 0.42 1" specular="0.3"/>
  </asset>

  <worldbody>
    <body name="d435i" childclass="d435i">
      <camera name="wrist_cam" quat="0 1 0 0" fovy="42.64250215979405" resolution="640 480"/>
      <!-- Housing 90 x 25 x 25 mm behind the lens (z < 0). -->
      <geom name="d435i_housing" size="0.045 0.0125 0.0125" pos="0 0 -0.0130" material="d435i_aluminium" mass="0.072"/>
      <geom name="d435i_lens" type="cylinder" size="0.005 0.0004" pos="0 0 -0.0005" material="d435i_glass" mass="0"/>
      <!-- Bracket to the flange (the flange axis is at y = +0.100 m, z = +0.025 m here). -->
      <geom name="d435i_bracket" size="0.012 0.022 0.009" pos="0 0.0345 -0.014" material="d435i_bracket" mass="0.05"/>
    </body>
  </worldbody>
</mujoco>
