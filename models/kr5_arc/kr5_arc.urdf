<?xml version='1.0' encoding='UTF-8'?>
<robot name="kr5_arc">
  <link name="base">
    <inertial>
      <origin xyz="0.0 0.0 0.07135707110136634" rpy="1.5707963267948966 -1.5707963267948966 0.0"/>
      <mass value="32.0"/>
      <inertia ixx="0.5261673825214366" ixy="0.0" ixz="0.0" iyy="0.32342847639396066" iyz="0.0" izz="0.32342847639396066"/>
    </inertial>
    <visual name="base_visual0">
      <geometry>
        <box size="0.33 0.33 0.11"/>
      </geometry>
      <origin xyz="0.0 0.0 0.055" rpy="0.0 -0.0 0.0"/>
      <material name="base_material0">
        <color rgba="0.2 0.2 0.22 1.0"/>
      </material>
    </visual>
    <visual name="base_visual1">
      <geometry>
        <cylinder radius="0.14" length="0.05"/>
      </geometry>
      <origin xyz="0.0 0.0 0.135" rpy="-0.0 -0.0 -1.5707963267948966"/>
      <material name="base_material1">
        <color rgba="0.2 0.2 0.22 1.0"/>
      </material>
    </visual>
    <collision name="base_collision0">
      <geometry>
        <box size="0.33 0.33 0.11"/>
      </geometry>
      <origin xyz="0.0 0.0 0.055" rpy="0.0 -0.0 0.0"/>
    </collision>
    <collision name="base_collision1">
      <geometry>
        <cylinder radius="0.14" length="0.05"/>
      </geometry>
      <origin xyz="0.0 0.0 0.135" rpy="-0.0 -0.0 -1.5707963267948966"/>
    </collision>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="0.09498354759004878 -0.014716123361752206 0.3043828894936507" rpy="0.05123174762866451 0.7904636668786007 -0.1426701033831772"/>
      <mass value="34.99999999999999"/>
      <inertia ixx="0.6906339508576231" ixy="0.0" ixz="0.0" iyy="0.6553092186769505" iyz="0.0" izz="0.2165271778088117"/>
    </inertial>
    <visual name="link1_visual0">
      <geometry>
        <cylinder radius="0.15" length="0.07999999999999999"/>
      </geometry>
      <origin xyz="0.0 0.0 0.2" rpy="-0.0 -0.0 -1.5707963267948966"/>
      <material name="link1_material0">
        <color rgba="1.0 0.45 0.0 1.0"/>
      </material>
    </visual>
    <visual name="link1_visual1">
      <geometry>
        <cylinder radius="0.1" length="0.212602916254693"/>
      </geometry>
      <origin xyz="0.11 0.0 0.32" rpy="-0.7188299996216244 -0.0 -1.5707963267948966"/>
      <material name="link1_material1">
        <color rgba="1.0 0.45 0.0 1.0"/>
      </material>
    </visual>
    <visual name="link1_visual2">
      <geometry>
        <cylinder radius="0.1" length="0.14"/>
      </geometry>
      <origin xyz="0.18 -0.07 0.4" rpy="-1.5707963267948966 -1.5707963267948966 0.0"/>
      <material name="link1_material2">
        <color rgba="1.0 0.45 0.0 1.0"/>
      </material>
    </visual>
    <collision name="link1_collision0">
      <geometry>
        <cylinder radius="0.15" length="0.07999999999999999"/>
      </geometry>
      <origin xyz="0.0 0.0 0.2" rpy="-0.0 -0.0 -1.5707963267948966"/>
    </collision>
    <collision name="link1_collision1">
      <geometry>
        <cylinder radius="0.1" length="0.212602916254693"/>
      </geometry>
      <origin xyz="0.11 0.0 0.32" rpy="-0.7188299996216244 -0.0 -1.5707963267948966"/>
    </collision>
    <collision name="link1_collision2">
      <geometry>
        <cylinder radius="0.1" length="0.14"/>
      </geometry>
      <origin xyz="0.18 -0.07 0.4" rpy="-1.5707963267948966 -1.5707963267948966 0.0"/>
    </collision>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.26993050920654865 0.0 0.0963858898354992" rpy="1.553970459511136 -0.0 1.5707963267948966"/>
      <mass value="24.999999999999996"/>
      <inertia ixx="1.5337426334590667" ixy="0.0" ixz="0.0" iyy="1.532090957102524" iyz="0.0" izz="0.08232505245092464"/>
    </inertial>
    <visual name="link2_visual0">
      <geometry>
        <cylinder radius="0.095" length="0.17"/>
      </geometry>
      <origin xyz="0.0 0.0 0.085" rpy="-0.0 -0.0 -1.5707963267948966"/>
      <material name="link2_material0">
        <color rgba="1.0 0.45 0.0 1.0"/>
      </material>
    </visual>
    <visual name="link2_visual1">
      <geometry>
        <cylinder radius="0.075" length="0.6"/>
      </geometry>
      <origin xyz="0.3 0.0 0.1" rpy="-0.0 1.5707963267948966 0.0"/>
      <material name="link2_material1">
        <color rgba="1.0 0.45 0.0 1.0"/>
      </material>
    </visual>
    <visual name="link2_visual2">
      <geometry>
        <cylinder radius="0.08" length="0.14"/>
      </geometry>
      <origin xyz="0.6 0.0 0.1" rpy="-0.0 -0.0 -1.5707963267948966"/>
      <material name="link2_material2">
        <color rgba="1.0 0.45 0.0 1.0"/>
      </material>
    </visual>
    <collision name="link2_collision0">
      <geometry>
        <cylinder radius="0.095" length="0.17"/>
      </geometry>
      <origin xyz="0.0 0.0 0.085" rpy="-0.0 -0.0 -1.5707963267948966"/>
    </collision>
    <collision name="link2_collision1">
      <geometry>
        <cylinder radius="0.075" length="0.6"/>
      </geometry>
      <origin xyz="0.3 0.0 0.1" rpy="-0.0 1.5707963267948966 0.0"/>
    </collision>
    <collision name="link2_collision2">
      <geometry>
        <cylinder radius="0.08" length="0.14"/>
      </geometry>
      <origin xyz="0.6 0.0 0.1" rpy="-0.0 -0.0 -1.5707963267948966"/>
    </collision>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.0722916233198785 0.06319961716116682 -0.006494111772294121" rpy="-2.0025326882089622 -1.4290023797856146 3.1247004198803086"/>
      <mass value="20.0"/>
      <inertia ixx="0.2904190173322956" ixy="0.0" ixz="0.0" iyy="0.2515794358063738" iyz="0.0" izz="0.09581428983010826"/>
    </inertial>
    <visual name="link3_visual0">
      <geometry>
        <cylinder radius="0.085" length="0.12"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.03" rpy="-0.0 -0.0 -1.5707963267948966"/>
      <material name="link3_material0">
        <color rgba="1.0 0.45 0.0 1.0"/>
      </material>
    </visual>
    <visual name="link3_visual1">
      <geometry>
        <cylinder radius="0.08" length="0.12"/>
      </geometry>
      <origin xyz="0.06 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0"/>
      <material name="link3_material1">
        <color rgba="1.0 0.45 0.0 1.0"/>
      </material>
    </visual>
    <visual name="link3_visual2">
      <geometry>
        <cylinder radius="0.075" length="0.2"/>
      </geometry>
      <origin xyz="0.12 0.15 0.0" rpy="-1.5707963267948966 -1.5707963267948966 0.0"/>
      <material name="link3_material2">
        <color rgba="1.0 0.45 0.0 1.0"/>
      </material>
    </visual>
    <collision name="link3_collision0">
      <geometry>
        <cylinder radius="0.085" length="0.12"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.03" rpy="-0.0 -0.0 -1.5707963267948966"/>
    </collision>
    <collision name="link3_collision1">
      <geometry>
        <cylinder radius="0.08" length="0.12"/>
      </geometry>
      <origin xyz="0.06 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0"/>
    </collision>
    <collision name="link3_collision2">
      <geometry>
        <cylinder radius="0.075" length="0.2"/>
      </geometry>
      <origin xyz="0.12 0.15 0.0" rpy="-1.5707963267948966 -1.5707963267948966 0.0"/>
    </collision>
  </link>
  <link name="link4">
    <inertial>
      <origin xyz="0.0 0.0 -0.41000000000000003" rpy="3.141592653589793 -0.0 1.5707963267948963"/>
      <mass value="10.0"/>
      <inertia ixx="0.11857037037037038" ixy="0.0" ixz="0.0" iyy="0.11857037037037038" iyz="0.0" izz="0.0172"/>
    </inertial>
    <visual name="link4_visual0">
      <geometry>
        <cylinder radius="0.06" length="0.28"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.41000000000000003" rpy="3.141592653589793 -0.0 1.5707963267948966"/>
      <material name="link4_material0">
        <color rgba="1.0 0.45 0.0 1.0"/>
      </material>
    </visual>
    <collision name="link4_collision0">
      <geometry>
        <cylinder radius="0.06" length="0.28"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.41000000000000003" rpy="3.141592653589793 -0.0 1.5707963267948966"/>
    </collision>
  </link>
  <link name="link5">
    <inertial>
      <origin xyz="0.0 0.014712574850299403 0.0" rpy="1.5707963267948968 -0.0 0.0"/>
      <mass value="4.0"/>
      <inertia ixx="0.009053627630965615" ixy="0.0" ixz="0.0" iyy="0.008024765355516513" iyz="0.0" izz="0.006080994011976048"/>
    </inertial>
    <visual name="link5_visual0">
      <geometry>
        <cylinder radius="0.055" length="0.12"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="-0.0 -0.0 -1.5707963267948966"/>
      <material name="link5_material0">
        <color rgba="1.0 0.45 0.0 1.0"/>
      </material>
    </visual>
    <visual name="link5_visual1">
      <geometry>
        <cylinder radius="0.045" length="0.07"/>
      </geometry>
      <origin xyz="0.0 0.035 0.0" rpy="-1.5707963267948966 -1.5707963267948966 0.0"/>
      <material name="link5_material1">
        <color rgba="1.0 0.45 0.0 1.0"/>
      </material>
    </visual>
    <collision name="link5_collision0">
      <geometry>
        <cylinder radius="0.055" length="0.12"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="-0.0 -0.0 -1.5707963267948966"/>
    </collision>
    <collision name="link5_collision1">
      <geometry>
        <cylinder radius="0.045" length="0.07"/>
      </geometry>
      <origin xyz="0.0 0.035 0.0" rpy="-1.5707963267948966 -1.5707963267948966 0.0"/>
    </collision>
  </link>
  <link name="link6">
    <inertial>
      <origin xyz="0.0 0.0 -0.0975" rpy="3.141592653589793 -0.0 1.5707963267948963"/>
      <mass value="1.0"/>
      <inertia ixx="0.0005020833333333333" ixy="0.0" ixz="0.0" iyy="0.0005020833333333333" iyz="0.0" izz="0.0008"/>
    </inertial>
    <visual name="link6_visual0">
      <geometry>
        <cylinder radius="0.04" length="0.035"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.0975" rpy="3.141592653589793 -0.0 1.5707963267948966"/>
      <material name="link6_material0">
        <color rgba="0.2 0.2 0.22 1.0"/>
      </material>
    </visual>
    <collision name="link6_collision0">
      <geometry>
        <cylinder radius="0.04" length="0.035"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.0975" rpy="3.141592653589793 -0.0 1.5707963267948966"/>
    </collision>
  </link>
  <link name="flange"/>
  <link name="fixture">
    <inertial>
      <origin xyz="0.03466063348416289 0.02310708898944193 0.037817105189654206" rpy="0.7764345786035125 0.5356865682463416 1.461702715595307"/>
      <mass value="0.40499999999999997"/>
      <inertia ixx="0.0005610246455006124" ixy="0.0" ixz="0.0" iyy="0.0005075236944781123" iyz="0.0" izz="0.000335566391751944"/>
    </inertial>
    <visual name="fixture_visual0">
      <geometry>
        <box size="0.09 0.07 0.06"/>
      </geometry>
      <origin xyz="0.03 0.02 0.03" rpy="0.0 -0.0 0.0"/>
      <material name="fixture_material0">
        <color rgba="0.75 0.75 0.78 1.0"/>
      </material>
    </visual>
    <visual name="fixture_visual1">
      <geometry>
        <box size="0.04 0.04 0.04"/>
      </geometry>
      <origin xyz="0.06 0.04 0.08" rpy="0.0 -0.0 0.0"/>
      <material name="fixture_material1">
        <color rgba="0.75 0.75 0.78 1.0"/>
      </material>
    </visual>
    <collision name="fixture_collision0">
      <geometry>
        <box size="0.09 0.07 0.06"/>
      </geometry>
      <origin xyz="0.03 0.02 0.03" rpy="0.0 -0.0 0.0"/>
    </collision>
    <collision name="fixture_collision1">
      <geometry>
        <box size="0.04 0.04 0.04"/>
      </geometry>
      <origin xyz="0.06 0.04 0.08" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="smr">
    <visual name="smr_visual">
      <geometry>
        <sphere radius="0.00635"/>
      </geometry>
    </visual>
  </link>
  <link name="photo_0">
    <visual name="photo_0_visual">
      <geometry>
        <cylinder radius="0.003" length="0.0004"/>
      </geometry>
    </visual>
  </link>
  <link name="photo_1">
    <visual name="photo_1_visual">
      <geometry>
        <cylinder radius="0.003" length="0.0004"/>
      </geometry>
    </visual>
  </link>
  <link name="photo_2">
    <visual name="photo_2_visual">
      <geometry>
        <cylinder radius="0.003" length="0.0004"/>
      </geometry>
    </visual>
  </link>
  <link name="photo_3">
    <visual name="photo_3_visual">
      <geometry>
        <cylinder radius="0.003" length="0.0004"/>
      </geometry>
    </visual>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="800.0" velocity="2.6878070480712677" lower="-2.705260340591211" upper="2.705260340591211"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.18 0.0 0.4" rpy="-1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="900.0" velocity="2.6878070480712677" lower="-3.141592653589793" upper="1.1344640137963142"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.6 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="450.0" velocity="3.9793506945470716" lower="-1.8325957145940461" upper="1.1868238913561442"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.12 0.0 0.0" rpy="1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="60.0" velocity="5.98647933434055" lower="-6.1086523819801535" upper="6.1086523819801535"/>
  </joint>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0.0 0.0 -0.62" rpy="-1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="50.0" velocity="6.702064327658226" lower="-2.2689280275926285" upper="2.2689280275926285"/>
  </joint>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="30.0" velocity="12.583823906879116" lower="-6.1086523819801535" upper="6.1086523819801535"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="link6"/>
    <child link="flange"/>
    <origin xyz="0.0 0.0 -0.115" rpy="3.141592653589793 -0.0 0.0"/>
  </joint>
  <joint name="fixture_joint" type="fixed">
    <parent link="flange"/>
    <child link="fixture"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="smr_joint" type="fixed">
    <parent link="fixture"/>
    <child link="smr"/>
    <origin xyz="0.06 0.04 0.1" rpy="-0.0 -0.0 -1.5707963267948966"/>
  </joint>
  <joint name="photo_0_joint" type="fixed">
    <parent link="fixture"/>
    <child link="photo_0"/>
    <origin xyz="0.08 0.04 0.08" rpy="-0.0 1.5707963267948966 0.0"/>
  </joint>
  <joint name="photo_1_joint" type="fixed">
    <parent link="fixture"/>
    <child link="photo_1"/>
    <origin xyz="0.06 0.06 0.08" rpy="-1.5707963267948966 -1.5707963267948966 0.0"/>
  </joint>
  <joint name="photo_2_joint" type="fixed">
    <parent link="fixture"/>
    <child link="photo_2"/>
    <origin xyz="0.039999999999999994 0.04 0.08" rpy="-0.0 -1.5707963267948966 0.0"/>
  </joint>
  <joint name="photo_3_joint" type="fixed">
    <parent link="fixture"/>
    <child link="photo_3"/>
    <origin xyz="0.06 0.02 0.08" rpy="1.5707963267948966 1.5707963267948966 0.0"/>
  </joint>
</robot>
