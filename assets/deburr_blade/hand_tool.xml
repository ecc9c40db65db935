<mujoco model="deburr_hand_tool">
  <!--
    The manual deburring tool as the expert holds it in the demonstrations (thesis ch. 5):
    the robot tool's handle and blade without the 3D-printed base, and a simple hand and
    forearm that grip the handle and hide part of it. Both are mocap bodies (moved by the
    demonstration, not by physics) with no contacts.
    Body frame of "hand_tool" = the robot tool's base frame (z along the handle toward the
    blade), so the blade and the TCP sit where they sit on the robot (blade.xml, README.md):
    the demonstrated T' and the robot's T' are the same transform.
  -->
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="hand_tool">
      <geom contype="0" conaffinity="0" group="1" density="0"/>
      <site group="4" rgba="1 0 0 1" size="0.0008"/>
    </default>
  </default>

  <asset>
    <material name="hand_handle_steel" rgba="0.55 0.56 0.58 1" specular="0.7" shininess="0.7"/>
    <material name="hand_blade_steel" rgba="0.78 0.79 0.82 1" specular="0.9" shininess="0.9"/>
    <material name="hand_edge_mark" rgba="0.85 0.1 0.1 1" specular="0.5"/>
    <material name="skin" rgba="0.80 0.62 0.50 1" specular="0.1"/>
    <material name="sleeve" rgba="0.20 0.28 0.45 1" specular="0.05"/>
  </asset>

  <worldbody>
    <body name="hand_tool" mocap="true" childclass="hand_tool" pos="0 0 -1">
      <!-- The handle, 130 mm long: z = 20 ... 150 mm (the robot's base holds its top 100 mm). -->
      <geom name="hand_tool_handle" type="cylinder" size="0.006 0.065" pos="0 0 0.085" material="hand_handle_steel"/>
      <site name="hand_tool_tcp" pos="-0.009322180719418439 -0.007556252155301802 0.166"
        quat="0.3340296444293007 0 0 -0.9425625690862305"/>
      <body name="hand_blade" pos="-0.009322180719418439 -0.007556252155301802 0.166"
        quat="0.3340296444293007 0 0 -0.9425625690862305">
        <geom name="hand_tool_blade" type="box" size="0.006 0.0005 0.008" pos="-0.006 0 -0.008"
          material="hand_blade_steel"/>
        <geom name="hand_tool_edge" type="box" size="0.005 0.0006 0.0004" pos="-0.005 0 -0.0004"
          material="hand_edge_mark"/>
      </body>
    </body>
    <!-- Fist around the handle's upper part and the forearm behind it, posed per frame from the
         tool's pose and the demonstration's grip (deburr_env/lfd/hand_tool.py). Frame: origin on the
         handle axis, z along it, x toward the forearm. -->
    <body name="hand" mocap="true" childclass="hand_tool" pos="0 0 -1">
      <geom name="hand_fist" type="ellipsoid" size="0.030 0.024 0.036" pos="0.012 0 0" material="skin"/>
      <geom name="hand_thumb" type="capsule" size="0.009 0.018" pos="-0.008 0.014 0.010" euler="0.5 0 0"
        material="skin"/>
      <geom name="hand_forearm" type="capsule" size="0.030 0.11" pos="0.10 0 -0.11" euler="0 -0.75 0"
        material="sleeve"/>
    </body>
  </worldbody>
</mujoco>
