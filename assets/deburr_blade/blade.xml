<mujoco model="deburr_blade">
  <!--
    Robotic deburring tool of the thesis (ch. 6.1): a 100 mm base bolted to the
    flange, a handle and a flat blade whose straight cutting edge ends at the
    tip (the TCP). Body frame = tool base frame = flange frame (z outward).
    TCP frame (site "tcp"): x parallel to the cutting edge, z along the tool
    axis away from the flange. The cutting edge runs from the tip to the site
    "blade_heel" along -x_tcp; the blade cuts while it moves along -x_tcp
    (its sharp side). Derivation in README.md.
  -->
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="deburr_blade">
      <default class="tool_visual">
        <geom type="cylinder" contype="0" conaffinity="0" group="2"/>
      </default>
      <default class="tool_collision">
        <geom group="3" contype="1" conaffinity="1" rgba="0.9 0.4 0.2 0.4"/>
      </default>
      <site group="4" rgba="1 0 0 1" size="0.0008"/>
    </default>
  </default>

  <asset>
    <material name="tool_base_pla" rgba="0.15 0.35 0.75 1" specular="0.2"/>
    <material name="handle_steel" rgba="0.55 0.56 0.58 1" specular="0.7" shininess="0.7"/>
    <material name="blade_steel" rgba="0.78 0.79 0.82 1" specular="0.9" shininess="0.9"/>
    <material name="edge_mark" rgba="0.85 0.1 0.1 1" specular="0.5"/>
  </asset>

  <worldbody>
    <body name="deburr_tool" childclass="deburr_blade">
      <!-- 3D-printed base, 100 mm long (thesis 6.1); M6 bolt circle 50 mm. -->
      <geom name="tool_base" class="tool_visual" size="0.025 0.05" pos="0 0 0.05" material="tool_base_pla"
        mass="0.25"/>
      <geom class="tool_collision" type="cylinder" size="0.025 0.05" pos="0 0 0.05" density="0"/>
      <!-- Flange face: the 6-axis force/torque sensor's frame (sensors added by the cell, deburr_env/sim/cell.py). -->
      <site name="ft_sensor" pos="0 0 0"/>
      <!-- Handle of the manual tool, clamped in the base, on the tool axis. -->
      <geom name="tool_handle" class="tool_visual" size="0.006 0.025" pos="0 0 0.125" material="handle_steel"
        mass="0.04"/>
      <geom class="tool_collision" type="cylinder" size="0.006 0.025" pos="0 0 0.125" density="0"/>
      <!-- Blade frame = TCP frame: p = Rz(-theta) (12, 0, 166) mm, R = Rz(-theta), theta = 140.97 deg.
           "tcp" is the TCP the controller was calibrated with, on the tool; the blade body carries
           the real edge ("blade_tip" to "blade_heel"), which a tool calibration error moves. -->
      <site name="tcp" pos="-0.009322180719418439 -0.007556252155301802 0.166"
        quat="0.3340296444293007 0 0 -0.9425625690862305"/>
      <body name="blade" pos="-0.009322180719418439 -0.007556252155301802 0.166"
        quat="0.3340296444293007 0 0 -0.9425625690862305">
        <site name="blade_tip" pos="0 0 0"/>
        <site name="blade_heel" pos="-0.010 0 0"/>
        <!-- Flat plate in the TCP x-z plane from the tool axis (x = -12 mm) to the tip. -->
        <geom name="blade_plate" class="tool_visual" type="box" size="0.006 0.0005 0.008" pos="-0.006 0 -0.008"
          material="blade_steel" mass="0.005"/>
        <geom name="blade_edge" class="tool_visual" type="box" size="0.005 0.0006 0.0004" pos="-0.005 0 -0.0004"
          material="edge_mark" mass="0"/>
        <geom class="tool_collision" type="box" size="0.006 0.0005 0.008" pos="-0.006 0 -0.008" density="0"/>
      </body>
    </body>
  </worldbody>
</mujoco>
