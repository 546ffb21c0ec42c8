<!-- HRC Twin kitting cell. Same conventions, robot, rail, bench and human as cell.xml (metres;
     x along the bench, y towards the robot, z up; primitive geoms only, none collides). The robot
     picks parts of types A, B, C from three bins, puts them into the kit trays at slots L and R,
     and carries a finished tray to the outbound conveyor; the human refills the bins from the
     shelf, inspects kits at the slots, brings empty trays from the tray stack and works at the desk. -->
<mujoco model="hrc_kitting">
  <compiler autolimits="true" angle="radian"/>
  <option timestep="0.004" integrator="Euler"/>
  <size nkey="1" njmax="100" nconmax="10"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality shadowsize="0" offsamples="0"/>
  </visual>
  <default>
    <geom contype="0" conaffinity="0"/>
    <joint armature="0.5" damping="2"/>
    <site group="4"/>
    <general ctrllimited="false" biastype="affine"/>
    <default class="fixed"><geom rgba="0.55 0.55 0.58 1"/></default>
    <default class="link"><geom type="capsule" rgba="0.85 0.85 0.88 1"/></default>
    <default class="part_a"><geom type="box" size="0.02 0.02 0.015" rgba="0.9 0.3 0.2 1" mass="0.05"/></default>
    <default class="part_b"><geom type="box" size="0.02 0.02 0.015" rgba="0.2 0.4 0.9 1" mass="0.05"/></default>
    <default class="part_c"><geom type="box" size="0.02 0.02 0.015" rgba="0.95 0.85 0.1 1" mass="0.05"/></default>
    <default class="bin_wall"><geom type="box" rgba="0.45 0.45 0.48 1"/></default>
    <default class="tray"><geom type="box" size="0.14 0.09 0.025" rgba="0.85 0.75 0.55 0.5" mass="0.2"/></default>
    <default class="check"><geom type="box" size="0.025 0.012 0.003" rgba="0.2 0.8 0.3 1"/></default>
    <default class="shipped_kit"><geom type="box" size="0.14 0.09 0.025" rgba="0.3 0.5 0.3 1"/></default>
  </default>
  <worldbody>
    <light name="sun" pos="0 -1 4" dir="0 0.3 -1" directional="true" castshadow="false"/>
    <camera name="overview" pos="0 -5.4 6.8" xyaxes="1 0 0 0 0.8 0.6"/>
    <camera name="top" pos="0 -0.6 7.5" xyaxes="1 0 0 0 1 0"/>
    <camera name="side" pos="-5.4 -2.6 3.4" xyaxes="0.49 -0.87 0 0.45 0.25 0.86"/>
    <geom name="floor" type="plane" size="6 5 0.1" pos="0 -1 0" rgba="0.32 0.33 0.35 1"/>

    <!-- workbench 4.0 x 0.9, top at z = 0.80 -->
    <geom name="bench_top" class="fixed" type="box" pos="0 0 0.775" size="2.0 0.45 0.025" rgba="0.7 0.62 0.5 1"/>
    <geom name="bench_leg_l" class="fixed" type="box" pos="-1.9 0 0.375" size="0.05 0.4 0.375"/>
    <geom name="bench_leg_r" class="fixed" type="box" pos="1.9 0 0.375" size="0.05 0.4 0.375"/>

    <!-- stations. As in cell.xml, each station is a body at (x, 0, 0) holding its geoms and the
         sites where the robot (robot_*) and the human (human_*) work. Along the bench (x):
         outbound inlet, bin A, kit L, bin B, kit R, bin C; bins sit at the human's edge of the
         bench (y = -0.32, like cell.xml's feeders), kit slots in the middle (y = 0, like its
         slots), so the human's refill and inspection places lie next to the robot's work. -->
    <body name="bin_a" pos="-1.0 0 0">
      <geom name="bin_a" class="fixed" type="box" pos="0 -0.32 0.81" size="0.15 0.12 0.01" rgba="0.9 0.5 0.5 1"/>
      <geom name="bin_a_wall_front" class="bin_wall" pos="0 -0.435 0.84" size="0.15 0.005 0.02"/>
      <geom name="bin_a_wall_back" class="bin_wall" pos="0 -0.205 0.84" size="0.15 0.005 0.02"/>
      <geom name="bin_a_wall_left" class="bin_wall" pos="-0.145 -0.32 0.84" size="0.005 0.11 0.02"/>
      <geom name="bin_a_wall_right" class="bin_wall" pos="0.145 -0.32 0.84" size="0.005 0.11 0.02"/>
      <geom name="bin_a_p0" class="part_a" pos="-0.090 -0.350 0.835"/>
      <geom name="bin_a_p1" class="part_a" pos="-0.030 -0.350 0.835"/>
      <geom name="bin_a_p2" class="part_a" pos="0.030 -0.350 0.835"/>
      <geom name="bin_a_p3" class="part_a" pos="0.090 -0.350 0.835"/>
      <geom name="bin_a_p4" class="part_a" pos="-0.090 -0.290 0.835"/>
      <geom name="bin_a_p5" class="part_a" pos="-0.030 -0.290 0.835"/>
      <geom name="bin_a_p6" class="part_a" pos="0.030 -0.290 0.835"/>
      <geom name="bin_a_p7" class="part_a" pos="0.090 -0.290 0.835"/>
      <site name="robot_bin_a" pos="0 -0.32 0.85"/>
      <site name="human_bin_a" pos="0 -0.75 0"/>
    </body>
    <body name="kit_station_l" pos="-0.35 0 0">
      <geom name="kit_station_l" class="fixed" type="box" pos="0 0 0.802" size="0.15 0.1 0.002" rgba="0.4 0.4 0.4 1"/>
      <site name="robot_kit_l" pos="0 0 0.87"/>
      <site name="robot_kit_l_tray" pos="0 0 0.90"/>
      <site name="human_kit_l" pos="0 -0.75 0"/>
    </body>
    <body name="bin_b" pos="0.35 0 0">
      <geom name="bin_b" class="fixed" type="box" pos="0 -0.32 0.81" size="0.15 0.12 0.01" rgba="0.5 0.6 0.9 1"/>
      <geom name="bin_b_wall_front" class="bin_wall" pos="0 -0.435 0.84" size="0.15 0.005 0.02"/>
      <geom name="bin_b_wall_back" class="bin_wall" pos="0 -0.205 0.84" size="0.15 0.005 0.02"/>
      <geom name="bin_b_wall_left" class="bin_wall" pos="-0.145 -0.32 0.84" size="0.005 0.11 0.02"/>
      <geom name="bin_b_wall_right" class="bin_wall" pos="0.145 -0.32 0.84" size="0.005 0.11 0.02"/>
      <geom name="bin_b_p0" class="part_b" pos="-0.090 -0.350 0.835"/>
      <geom name="bin_b_p1" class="part_b" pos="-0.030 -0.350 0.835"/>
      <geom name="bin_b_p2" class="part_b" pos="0.030 -0.350 0.835"/>
      <geom name="bin_b_p3" class="part_b" pos="0.090 -0.350 0.835"/>
      <geom name="bin_b_p4" class="part_b" pos="-0.090 -0.290 0.835"/>
      <geom name="bin_b_p5" class="part_b" pos="-0.030 -0.290 0.835"/>
      <geom name="bin_b_p6" class="part_b" pos="0.030 -0.290 0.835"/>
      <geom name="bin_b_p7" class="part_b" pos="0.090 -0.290 0.835"/>
      <site name="robot_bin_b" pos="0 -0.32 0.85"/>
      <site name="human_bin_b" pos="0 -0.75 0"/>
    </body>
    <body name="kit_station_r" pos="1.0 0 0">
      <geom name="kit_station_r" class="fixed" type="box" pos="0 0 0.802" size="0.15 0.1 0.002" rgba="0.4 0.4 0.4 1"/>
      <site name="robot_kit_r" pos="0 0 0.87"/>
      <site name="robot_kit_r_tray" pos="0 0 0.90"/>
      <site name="human_kit_r" pos="0 -0.75 0"/>
    </body>
    <body name="bin_c" pos="1.7 0 0">
      <geom name="bin_c" class="fixed" type="box" pos="0 -0.32 0.81" size="0.15 0.12 0.01" rgba="0.9 0.85 0.5 1"/>
      <geom name="bin_c_wall_front" class="bin_wall" pos="0 -0.435 0.84" size="0.15 0.005 0.02"/>
      <geom name="bin_c_wall_back" class="bin_wall" pos="0 -0.205 0.84" size="0.15 0.005 0.02"/>
      <geom name="bin_c_wall_left" class="bin_wall" pos="-0.145 -0.32 0.84" size="0.005 0.11 0.02"/>
      <geom name="bin_c_wall_right" class="bin_wall" pos="0.145 -0.32 0.84" size="0.005 0.11 0.02"/>
      <geom name="bin_c_p0" class="part_c" pos="-0.090 -0.350 0.835"/>
      <geom name="bin_c_p1" class="part_c" pos="-0.030 -0.350 0.835"/>
      <geom name="bin_c_p2" class="part_c" pos="0.030 -0.350 0.835"/>
      <geom name="bin_c_p3" class="part_c" pos="0.090 -0.350 0.835"/>
      <geom name="bin_c_p4" class="part_c" pos="-0.090 -0.290 0.835"/>
      <geom name="bin_c_p5" class="part_c" pos="-0.030 -0.290 0.835"/>
      <geom name="bin_c_p6" class="part_c" pos="0.030 -0.290 0.835"/>
      <geom name="bin_c_p7" class="part_c" pos="0.090 -0.290 0.835"/>
      <site name="robot_bin_c" pos="0 -0.32 0.85"/>
      <site name="human_bin_c" pos="0 -0.75 0"/>
    </body>

    <!-- linear rail behind the bench (y = 0.75); carriage top at z = 0.80 -->
    <geom name="rail" class="fixed" type="box" pos="0 0.75 0.38" size="1.95 0.09 0.38"/>
    <!-- the TCP target of the robot's tucked home pose -->
    <site name="robot_home" pos="0 0.5 1.3"/>

    <!-- outbound conveyor at the -x end: the robot puts a finished kit's tray on its inlet at
         x = -1.7 (on the bench, where cell.xml's crate station A is); shipped kits run off
         beyond the bench end -->
    <body name="outbound" pos="-1.7 0 0">
      <geom name="outbound" class="fixed" type="box" pos="-0.875 0 0.815" size="1.075 0.16 0.015" rgba="0.35 0.35 0.4 1"/>
      <geom name="outbound_frame" class="fixed" type="box" pos="-1.125 0 0.4" size="0.775 0.12 0.4"/>
      <geom name="outbound_k0" class="shipped_kit" pos="-0.32 0 0.855"/>
      <geom name="outbound_k1" class="shipped_kit" pos="-0.61 0 0.855"/>
      <geom name="outbound_k2" class="shipped_kit" pos="-0.90 0 0.855"/>
      <geom name="outbound_k3" class="shipped_kit" pos="-1.19 0 0.855"/>
      <geom name="outbound_k4" class="shipped_kit" pos="-1.48 0 0.855"/>
      <geom name="outbound_k5" class="shipped_kit" pos="-1.77 0 0.855"/>
      <site name="robot_outbound" pos="0 0 0.93"/>
    </body>

    <!-- human side: part shelf and empty-tray stack at the +x end, operator desk away from the bench -->
    <body name="shelf" pos="2.8 0 0">
      <geom name="shelf" class="fixed" type="box" pos="0 -0.95 0.9" size="0.25 0.6 0.9" rgba="0.5 0.45 0.4 1"/>
      <site name="human_shelf" pos="-0.55 -0.95 0"/>
    </body>
    <body name="tray_stack" pos="2.7 0 0">
      <geom name="tray_stack" class="fixed" type="box" pos="0 -2.0 0.35" size="0.09 0.14 0.35" rgba="0.85 0.75 0.55 1"/>
      <site name="human_tray_stack" pos="-0.45 -2.0 0"/>
    </body>
    <body name="desk" pos="0 0 0">
      <geom name="desk" class="fixed" type="box" pos="0 -3.0 0.37" size="0.6 0.35 0.37" rgba="0.45 0.4 0.35 1"/>
      <site name="human_desk" pos="0 -2.4 0"/>
    </body>

    <!-- the human: a kinematic volume (0.5 x 0.4 x 1.8) moved by the human FSM; it starts at the desk -->
    <body name="human" mocap="true" pos="0 -2.4 0.9">
      <geom name="human" type="box" size="0.25 0.2 0.9" rgba="0.95 0.75 0.2 0.85"/>
    </body>

    <!-- kit trays at slots L / R (removable: mocap), with the kit's content and the inspection tag -->
    <body name="kit_l" mocap="true" pos="-0.35 0 0.805">
      <geom name="kit_l" class="tray" pos="0 0 0.025"/>
        <geom name="kit_l_a0" class="part_a" pos="-0.090 0.020 0.025"/>
        <geom name="kit_l_a1" class="part_a" pos="-0.030 0.020 0.025"/>
        <geom name="kit_l_b0" class="part_b" pos="0.030 0.020 0.025"/>
        <geom name="kit_l_c0" class="part_c" pos="0.090 0.020 0.025"/>
      <geom name="kit_l_check" class="check" pos="0.100 -0.065 0.053"/>
    </body>
    <body name="kit_r" mocap="true" pos="1.0 0 0.805">
      <geom name="kit_r" class="tray" pos="0 0 0.025"/>
        <geom name="kit_r_a0" class="part_a" pos="-0.090 0.020 0.025"/>
        <geom name="kit_r_a1" class="part_a" pos="-0.030 0.020 0.025"/>
        <geom name="kit_r_b0" class="part_b" pos="0.030 0.020 0.025"/>
        <geom name="kit_r_c0" class="part_c" pos="0.090 0.020 0.025"/>
      <geom name="kit_r_check" class="check" pos="0.100 -0.065 0.053"/>
    </body>

    <!-- the robot: carriage on the rail (slide x) and a UR10e-class 6-DoF arm -->
    <body name="carriage" pos="0 0.75 0.8">
      <joint name="rail" type="slide" axis="1 0 0" range="-1.7 1.7" armature="20" damping="50"/>
      <geom name="carriage" type="box" pos="0 0 -0.03" size="0.2 0.14 0.03" mass="30" rgba="0.3 0.3 0.35 1"/>
      <body name="base" pos="0 0 0">
        <geom name="base" type="cylinder" size="0.09 0.04" pos="0 0 0.04" mass="4" rgba="0.3 0.35 0.6 1"/>
        <body name="shoulder" pos="0 0 0.181">
          <joint name="shoulder_pan" axis="0 0 1" range="-6.28 6.28"/>
          <geom name="shoulder" class="link" fromto="0 0 -0.1 0 0 0.05" size="0.075" mass="7.4"/>
          <body name="upper_arm" pos="0 0.176 0">
            <joint name="shoulder_lift" axis="0 1 0" range="-6.28 6.28"/>
            <geom name="upper_arm" class="link" fromto="0 0 0 0 0 0.613" size="0.06" mass="12.9"/>
            <body name="forearm" pos="0 -0.137 0.613">
              <joint name="elbow" axis="0 1 0" range="-3.14 3.14"/>
              <geom name="forearm" class="link" fromto="0 0 0 0 0 0.572" size="0.05" mass="3.9"/>
              <body name="wrist_1" pos="0 0 0.572">
                <joint name="wrist_1" axis="0 1 0" range="-6.28 6.28"/>
                <geom name="wrist_1" class="link" fromto="0 -0.03 0 0 0.135 0" size="0.045" mass="1.2"/>
                <body name="wrist_2" pos="0 0.135 0">
                  <joint name="wrist_2" axis="0 0 1" range="-6.28 6.28"/>
                  <geom name="wrist_2" class="link" fromto="0 0 0 0 0 0.12" size="0.045" mass="1.2"/>
                  <body name="flange" pos="0 0 0.12">
                    <joint name="wrist_3" axis="0 1 0" range="-6.28 6.28"/>
                    <geom name="wrist_3" class="link" fromto="0 0 0 0 0.117 0" size="0.045" mass="0.6"/>
                    <!-- mounted tools and carried payloads follow the flange; the twin shows the
                         one the process state says is there (others are transparent) -->
                    <geom name="tool_component" type="cylinder" fromto="0 0.117 0 0 0.267 0" size="0.04" mass="0.01" rgba="0.2 0.2 0.2 1"/>
                    <geom name="tool_crate" type="box" pos="0 0.19 0" size="0.09 0.07 0.05" mass="0.01" rgba="0.2 0.2 0.2 0"/>
                    <geom name="payload_piece" type="cylinder" fromto="0 0.267 0 0 0.297 0" size="0.022" mass="0.001" rgba="0.9 0.3 0.2 0"/>
                    <geom name="payload_box" type="box" pos="0 0.307 0" size="0.12 0.04 0.07" mass="0.001" rgba="0.8 0.65 0.4 0"/>
                    <geom name="payload_crate" type="box" pos="0 0.387 0" size="0.2 0.12 0.15" mass="0.001" rgba="0.25 0.55 0.3 0"/>
                    <site name="tcp" pos="0 0.267 0"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <!-- position servos: force = kp (ctrl - q) - kv qdot -->
    <general name="rail" joint="rail" gainprm="60000" biasprm="0 -60000 -6000"/>
    <general name="shoulder_pan" joint="shoulder_pan" gainprm="3000" biasprm="0 -3000 -150"/>
    <general name="shoulder_lift" joint="shoulder_lift" gainprm="3000" biasprm="0 -3000 -150"/>
    <general name="elbow" joint="elbow" gainprm="2000" biasprm="0 -2000 -100"/>
    <general name="wrist_1" joint="wrist_1" gainprm="800" biasprm="0 -800 -40"/>
    <general name="wrist_2" joint="wrist_2" gainprm="800" biasprm="0 -800 -40"/>
    <general name="wrist_3" joint="wrist_3" gainprm="800" biasprm="0 -800 -40"/>
  </actuator>
  <keyframe>
    <key name="home" qpos="0 0 -1.2 2.4 -2.77 -1.5708 0" ctrl="0 0 -1.2 2.4 -2.77 -1.5708 0"/>
  </keyframe>
</mujoco>
