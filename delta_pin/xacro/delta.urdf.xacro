<?xml version="1.0"?>
<!--
  Rotary delta robot as open kinematic chains (delta_pin).

  The loops are NOT closed here: each leg ends in a frame `leg<i>_loop_a` that a closure
  constraint must pin to the platform frame `leg<i>_loop_b`. Actuated joints carry a
  <transmission>. Units: SI (m, kg, kg·m², rad).

  Tree:
    base_link ─ platform_x ─ platform_y ─ platform_z ─ platform ─ leg<i>_loop_b (fixed)
              ─ leg<i>_mount (fixed, at RA·u_i, yaw φ_i)
                  ─ leg<i>_motor (θ1, axis y = shaft w_i) ─ leg<i>_arm
                      ─ leg<i>_elbow_a (θ2, axis y, at L1 on x) ─ leg<i>_elbow
                          ─ leg<i>_elbow_b (β = π/2 − θ3, axis z) ─ leg<i>_forearm
                              ─ leg<i>_loop_a (fixed, at L2 on x)

  In a leg's frames x points along the arm (forearm), y along the motor shaft; a positive
  motor angle turns the arm tip down. The two elbow revolutes are the exact equivalent of the
  forearm parallelogram while the platform translates.

  Arguments: every geometric and inertial parameter and `mass_model`:
    lumped      the thesis's Method A/B model: uniform-rod arm, r_mass of each forearm pair
                at the elbow (rigid with the arm), the rest at the platform; forearms massless;
    distributed uniform-rod arm, each forearm as the mass and inertia of its two rods,
                the platform as its own disc;
    adams       the thesis's ADAMS layout: spheres of radius adams_sphere_radius, m1 at L1/2,
                m2 at the elbow, mp/3 + m2 at each platform joint.
-->
<robot name="delta" xmlns:xacro="http://www.ros.org/wiki/xacro">

  <!-- ===================================================================== arguments -->
  <xacro:arg name="mass_model" default="lumped"/>
  <xacro:arg name="L1" default="0.62"/>
  <xacro:arg name="L2" default="0.88"/>
  <xacro:arg name="RA" default="0.21"/>
  <xacro:arg name="RB" default="0.05"/>
  <xacro:arg name="m1" default="2.213"/>
  <xacro:arg name="m2" default="0.6575"/>
  <xacro:arg name="mp" default="0.51"/>
  <xacro:arg name="payload" default="0.0"/>
  <xacro:arg name="m_elbow" default="0.0"/>
  <xacro:arg name="I_motor" default="0.0"/>
  <xacro:arg name="r_mass" default="0.5"/>
  <xacro:arg name="phi1" default="${150 * pi / 180}"/>
  <xacro:arg name="phi2" default="${270 * pi / 180}"/>
  <xacro:arg name="phi3" default="${30 * pi / 180}"/>
  <xacro:arg name="theta1_min" default="${-pi / 2}"/>
  <xacro:arg name="theta1_max" default="${pi / 2}"/>
  <xacro:arg name="theta2_min" default="${5 * pi / 180}"/>
  <xacro:arg name="theta2_max" default="${175 * pi / 180}"/>
  <xacro:arg name="theta3_min" default="${45 * pi / 180}"/>
  <xacro:arg name="theta3_max" default="${135 * pi / 180}"/>
  <xacro:arg name="x_min" default="-0.4"/>
  <xacro:arg name="x_max" default="0.4"/>
  <xacro:arg name="y_min" default="-0.4"/>
  <xacro:arg name="y_max" default="0.4"/>
  <xacro:arg name="z_min" default="-0.75"/>
  <xacro:arg name="z_max" default="-0.3"/>
  <xacro:arg name="adams_sphere_radius" default="0.05"/>
  <!-- Per-leg geometry: L1_<i>, L2_<i>, RA_<i>, RB_<i> (i = 1, 2, 3) give leg i its own arm, forearm,
       base radius and platform radius; each defaults to the scalar argument (L1 …), so a symmetric
       robot needs only those. phi<i> is leg i's azimuth (its motor's and its platform joint's). -->
  <xacro:arg name="L1_1" default="$(arg L1)"/>
  <xacro:arg name="L1_2" default="$(arg L1)"/>
  <xacro:arg name="L1_3" default="$(arg L1)"/>
  <xacro:arg name="L2_1" default="$(arg L2)"/>
  <xacro:arg name="L2_2" default="$(arg L2)"/>
  <xacro:arg name="L2_3" default="$(arg L2)"/>
  <xacro:arg name="RA_1" default="$(arg RA)"/>
  <xacro:arg name="RA_2" default="$(arg RA)"/>
  <xacro:arg name="RA_3" default="$(arg RA)"/>
  <xacro:arg name="RB_1" default="$(arg RB)"/>
  <xacro:arg name="RB_2" default="$(arg RB)"/>
  <xacro:arg name="RB_3" default="$(arg RB)"/>
  <!-- Per-motor rotor inertia: I_motor_<i> is motor i's about its shaft, defaulting to I_motor. -->
  <xacro:arg name="I_motor_1" default="$(arg I_motor)"/>
  <xacro:arg name="I_motor_2" default="$(arg I_motor)"/>
  <xacro:arg name="I_motor_3" default="$(arg I_motor)"/>

  <xacro:property name="mass_model" value="$(arg mass_model)"/>
  <xacro:property name="L1" value="${$(arg L1)}"/>
  <xacro:property name="L2" value="${$(arg L2)}"/>
  <xacro:property name="RA" value="${$(arg RA)}"/>
  <xacro:property name="RB" value="${$(arg RB)}"/>
  <xacro:property name="m1" value="${$(arg m1)}"/>
  <xacro:property name="m2" value="${$(arg m2)}"/>
  <xacro:property name="mp" value="${$(arg mp)}"/>
  <xacro:property name="payload" value="${$(arg payload)}"/>
  <xacro:property name="m_elbow" value="${$(arg m_elbow)}"/>
  <xacro:property name="r_mass" value="${$(arg r_mass)}"/>
  <xacro:property name="sphere_r" value="${$(arg adams_sphere_radius)}"/>

  <!-- Limits are those of the workspace analysis; efforts and speeds are not modelled. -->
  <xacro:property name="effort" value="1000.0"/>
  <xacro:property name="speed" value="100.0"/>

  <xacro:if value="${mass_model not in ['lumped', 'distributed', 'adams']}">
    ${xacro.fatal("unknown mass_model '" + mass_model + "'; expected lumped, distributed or adams")}
  </xacro:if>

  <!-- ===================================================================== materials -->
  <material name="base_grey"><color rgba="0.55 0.57 0.60 1"/></material>
  <material name="arm_orange"><color rgba="0.93 0.46 0.10 1"/></material>
  <material name="forearm_steel"><color rgba="0.75 0.78 0.82 1"/></material>
  <material name="platform_blue"><color rgba="0.15 0.40 0.80 1"/></material>
  <material name="joint_dark"><color rgba="0.15 0.15 0.15 1"/></material>

  <!-- ===================================================================== inertial blocks -->
  <xacro:macro name="point_mass" params="mass x:=0">
    <inertial>
      <origin xyz="${x} 0 0" rpy="0 0 0"/>
      <mass value="${mass}"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </xacro:macro>

  <xacro:macro name="sphere_mass" params="mass x:=0">
    <inertial>
      <origin xyz="${x} 0 0" rpy="0 0 0"/>
      <mass value="${mass}"/>
      <inertia ixx="${0.4 * mass * sphere_r**2}" ixy="0" ixz="0"
               iyy="${0.4 * mass * sphere_r**2}" iyz="0" izz="${0.4 * mass * sphere_r**2}"/>
    </inertial>
  </xacro:macro>

  <!-- A thin uniform rod of length `length` along x from the link origin; `extra_iyy` adds a
       massless rotor inertia about the y axis (parallel-axis free since it has no mass). -->
  <xacro:macro name="rod_mass" params="mass length extra_iyy:=0">
    <inertial>
      <origin xyz="${length / 2} 0 0" rpy="0 0 0"/>
      <mass value="${mass}"/>
      <inertia ixx="0" ixy="0" ixz="0"
               iyy="${mass * length**2 / 12 + extra_iyy}" iyz="0" izz="${mass * length**2 / 12}"/>
    </inertial>
  </xacro:macro>

  <!-- A fixed child link that only carries mass (Pinocchio merges it into its parent body). -->
  <xacro:macro name="mass_link" params="name parent x:=0 *inertial">
    <joint name="${name}_fix" type="fixed">
      <parent link="${parent}"/>
      <child link="${name}"/>
      <origin xyz="${x} 0 0" rpy="0 0 0"/>
    </joint>
    <link name="${name}">
      <xacro:insert_block name="inertial"/>
    </link>
  </xacro:macro>

  <!-- Per mass model: what the arm, the elbow, the forearm and the platform carry (l1, l2, rb: the leg's;
       i_motor: its motor's rotor inertia). -->
  <xacro:macro name="arm_inertial_lumped" params="l1 i_motor">
    <xacro:rod_mass mass="${m1}" length="${l1}" extra_iyy="${i_motor}"/>
  </xacro:macro>
  <xacro:macro name="arm_inertial_distributed" params="l1 i_motor">
    <xacro:rod_mass mass="${m1}" length="${l1}" extra_iyy="${i_motor}"/>
  </xacro:macro>
  <xacro:macro name="arm_inertial_adams" params="l1 i_motor">
    <inertial>
      <origin xyz="${l1 / 2} 0 0" rpy="0 0 0"/>
      <mass value="${m1}"/>
      <inertia ixx="${0.4 * m1 * sphere_r**2}" ixy="0" ixz="0"
               iyy="${0.4 * m1 * sphere_r**2 + i_motor}" iyz="0" izz="${0.4 * m1 * sphere_r**2}"/>
    </inertial>
  </xacro:macro>

  <xacro:macro name="elbow_masses_lumped" params="i l1">
    <xacro:mass_link name="leg${i}_elbow_mass" parent="leg${i}_arm" x="${l1}">
      <xacro:point_mass mass="${m_elbow + 2 * r_mass * m2}"/>
    </xacro:mass_link>
  </xacro:macro>
  <xacro:macro name="elbow_masses_distributed" params="i l1">
    <xacro:mass_link name="leg${i}_elbow_mass" parent="leg${i}_arm" x="${l1}">
      <xacro:point_mass mass="${m_elbow}"/>
    </xacro:mass_link>
  </xacro:macro>
  <xacro:macro name="elbow_masses_adams" params="i l1">
    <xacro:mass_link name="leg${i}_elbow_mass" parent="leg${i}_arm" x="${l1}">
      <xacro:sphere_mass mass="${m_elbow + m2}"/>
    </xacro:mass_link>
  </xacro:macro>

  <xacro:macro name="forearm_inertial_lumped" params="l2"/>
  <xacro:macro name="forearm_inertial_distributed" params="l2">
    <xacro:rod_mass mass="${2 * m2}" length="${l2}"/>
  </xacro:macro>
  <xacro:macro name="forearm_inertial_adams" params="l2"/>

  <xacro:macro name="platform_masses_lumped" params="">
    <xacro:mass_link name="platform_mass" parent="platform">
      <xacro:point_mass mass="${mp + payload + 6 * (1 - r_mass) * m2}"/>
    </xacro:mass_link>
  </xacro:macro>
  <xacro:macro name="platform_masses_distributed" params="">
    <xacro:mass_link name="platform_mass" parent="platform">
      <inertial>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <mass value="${mp + payload}"/>
        <inertia ixx="${mp * RB**2 / 4}" ixy="0" ixz="0" iyy="${mp * RB**2 / 4}" iyz="0" izz="${mp * RB**2 / 2}"/>
      </inertial>
    </xacro:mass_link>
  </xacro:macro>
  <xacro:macro name="platform_masses_adams" params="">
    <xacro:mass_link name="platform_mass" parent="platform">
      <xacro:point_mass mass="${payload}"/>
    </xacro:mass_link>
    <xacro:platform_joint_sphere i="1" phi="${$(arg phi1)}" rb="${$(arg RB_1)}"/>
    <xacro:platform_joint_sphere i="2" phi="${$(arg phi2)}" rb="${$(arg RB_2)}"/>
    <xacro:platform_joint_sphere i="3" phi="${$(arg phi3)}" rb="${$(arg RB_3)}"/>
  </xacro:macro>
  <xacro:macro name="platform_joint_sphere" params="i phi rb">
    <joint name="leg${i}_platform_mass_fix" type="fixed">
      <parent link="platform"/>
      <child link="leg${i}_platform_mass"/>
      <origin xyz="${rb * cos(phi)} ${rb * sin(phi)} 0" rpy="0 0 0"/>
    </joint>
    <link name="leg${i}_platform_mass">
      <xacro:sphere_mass mass="${mp / 3 + m2}"/>
    </link>
  </xacro:macro>

  <!-- ===================================================================== fixed base -->
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="${RA + 0.04}" length="0.02"/></geometry>
      <material name="base_grey"/>
    </visual>
  </link>

  <!-- ===================================================================== platform -->
  <xacro:macro name="slide" params="name parent child axis lower upper">
    <joint name="${name}" type="prismatic">
      <parent link="${parent}"/>
      <child link="${child}"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <axis xyz="${axis}"/>
      <limit lower="${lower}" upper="${upper}" effort="${effort}" velocity="${speed}"/>
    </joint>
  </xacro:macro>
  <xacro:slide name="platform_x" parent="base_link" child="platform_slide_x" axis="1 0 0"
               lower="${$(arg x_min)}" upper="${$(arg x_max)}"/>
  <link name="platform_slide_x"/>
  <xacro:slide name="platform_y" parent="platform_slide_x" child="platform_slide_y" axis="0 1 0"
               lower="${$(arg y_min)}" upper="${$(arg y_max)}"/>
  <link name="platform_slide_y"/>
  <xacro:slide name="platform_z" parent="platform_slide_y" child="platform" axis="0 0 1"
               lower="${$(arg z_min)}" upper="${$(arg z_max)}"/>
  <link name="platform">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="${RB + 0.02}" length="0.02"/></geometry>
      <material name="platform_blue"/>
    </visual>
  </link>
  <xacro:call macro="platform_masses_${mass_model}"/>

  <!-- ===================================================================== legs -->
  <xacro:macro name="leg" params="i phi l1 l2 ra rb i_motor">
    <joint name="leg${i}_mount" type="fixed">
      <parent link="base_link"/>
      <child link="leg${i}_mount"/>
      <origin xyz="${ra * cos(phi)} ${ra * sin(phi)} 0" rpy="0 0 ${phi}"/>
    </joint>
    <link name="leg${i}_mount">
      <visual>
        <origin xyz="0 0 0" rpy="${pi / 2} 0 0"/>
        <geometry><cylinder radius="0.035" length="0.08"/></geometry>
        <material name="joint_dark"/>
      </visual>
    </link>

    <joint name="leg${i}_motor" type="revolute">
      <parent link="leg${i}_mount"/>
      <child link="leg${i}_arm"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <limit lower="${$(arg theta1_min)}" upper="${$(arg theta1_max)}" effort="${effort}" velocity="${speed}"/>
    </joint>
    <link name="leg${i}_arm">
      <xacro:call macro="arm_inertial_${mass_model}" l1="${l1}" i_motor="${i_motor}"/>
      <visual>
        <origin xyz="${l1 / 2} 0 0" rpy="0 ${pi / 2} 0"/>
        <geometry><cylinder radius="0.02" length="${l1}"/></geometry>
        <material name="arm_orange"/>
      </visual>
    </link>
    <xacro:call macro="elbow_masses_${mass_model}" i="${i}" l1="${l1}"/>

    <joint name="leg${i}_elbow_a" type="revolute">
      <parent link="leg${i}_arm"/>
      <child link="leg${i}_elbow"/>
      <origin xyz="${l1} 0 0" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <limit lower="${$(arg theta2_min)}" upper="${$(arg theta2_max)}" effort="${effort}" velocity="${speed}"/>
    </joint>
    <link name="leg${i}_elbow">
      <visual>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry><sphere radius="0.03"/></geometry>
        <material name="joint_dark"/>
      </visual>
    </link>

    <!-- β = π/2 − θ3, so the θ3 limits map to [π/2 − θ3_max, π/2 − θ3_min]. -->
    <joint name="leg${i}_elbow_b" type="revolute">
      <parent link="leg${i}_elbow"/>
      <child link="leg${i}_forearm"/>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <axis xyz="0 0 1"/>
      <limit lower="${pi / 2 - $(arg theta3_max)}" upper="${pi / 2 - $(arg theta3_min)}"
             effort="${effort}" velocity="${speed}"/>
    </joint>
    <link name="leg${i}_forearm">
      <xacro:call macro="forearm_inertial_${mass_model}" l2="${l2}"/>
      <visual>
        <origin xyz="${l2 / 2} 0 0" rpy="0 ${pi / 2} 0"/>
        <geometry><cylinder radius="0.012" length="${l2}"/></geometry>
        <material name="forearm_steel"/>
      </visual>
    </link>

    <joint name="leg${i}_tip" type="fixed">
      <parent link="leg${i}_forearm"/>
      <child link="leg${i}_loop_a"/>
      <origin xyz="${l2} 0 0" rpy="0 0 0"/>
    </joint>
    <link name="leg${i}_loop_a">
      <visual>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry><sphere radius="0.02"/></geometry>
        <material name="joint_dark"/>
      </visual>
    </link>

    <joint name="leg${i}_socket" type="fixed">
      <parent link="platform"/>
      <child link="leg${i}_loop_b"/>
      <origin xyz="${rb * cos(phi)} ${rb * sin(phi)} 0" rpy="0 0 0"/>
    </joint>
    <link name="leg${i}_loop_b"/>

    <transmission name="leg${i}_motor_transmission">
      <type>transmission_interface/SimpleTransmission</type>
      <joint name="leg${i}_motor">
        <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
      </joint>
      <actuator name="motor${i}">
        <mechanicalReduction>1</mechanicalReduction>
      </actuator>
    </transmission>
  </xacro:macro>

  <xacro:leg i="1" phi="${$(arg phi1)}" l1="${$(arg L1_1)}" l2="${$(arg L2_1)}" ra="${$(arg RA_1)}" rb="${$(arg RB_1)}"
             i_motor="${$(arg I_motor_1)}"/>
  <xacro:leg i="2" phi="${$(arg phi2)}" l1="${$(arg L1_2)}" l2="${$(arg L2_2)}" ra="${$(arg RA_2)}" rb="${$(arg RB_2)}"
             i_motor="${$(arg I_motor_2)}"/>
  <xacro:leg i="3" phi="${$(arg phi3)}" l1="${$(arg L1_3)}" l2="${$(arg L2_3)}" ra="${$(arg RA_3)}" rb="${$(arg RB_3)}"
             i_motor="${$(arg I_motor_3)}"/>
</robot>
