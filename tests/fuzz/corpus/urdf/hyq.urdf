<?xml version="1.0"?>
<!-- HyQ for proprio. Written for this project from the published figures collected in
     shared/reference/hyq.md (HyQ kinematics manual v4.0, sensor datasheets); not a copy of any
     third-party URDF. Link frames: every leg link frame has z along the leg (pointing to the
     foot at q = 0), so the published link-frame centres of mass and inertias, given there with x
     along the leg, are re-expressed here (their x -> our -z, their z -> our x). The hip assembly
     centre of mass is simplified to 0.043 m below the HAA axis (unverified). Trunk: 60 kg.
     Total mass 85.8 kg. See datasets/robots/hyq/README.md. -->
<robot name="hyq">
  <link name="trunk">
    <inertial>
      <origin xyz="0.03 0 0.0036" rpy="0 0 0"/>
      <mass value="60.0"/>
      <inertia ixx="1.573" ixy="0" ixz="-0.203" iyy="8.502" iyz="0" izz="9.195"/>
    </inertial>
  </link>
  <!-- LF leg -->
  <link name="lf_hipassembly">
    <inertial><origin xyz="0 0 -0.043" rpy="0 0 0"/><mass value="2.93"/>
      <inertia ixx="0.0057" ixy="0" ixz="0" iyy="0.0549" iyz="0" izz="0.0507"/></inertial>
  </link>
  <link name="lf_upperleg">
    <inertial><origin xyz="0 -0.026 -0.151" rpy="0 0 0"/><mass value="2.64"/>
      <inertia ixx="0.0281" ixy="0" ixz="0" iyy="0.0272" iyz="0" izz="0.0037"/></inertial>
  </link>
  <link name="lf_lowerleg">
    <inertial><origin xyz="0 0 -0.125" rpy="0 0 0"/><mass value="0.88"/>
      <inertia ixx="0.0123" ixy="0" ixz="0" iyy="0.0126" iyz="0" izz="0.00047"/></inertial>
  </link>
  <link name="lf_foot"/>
  <joint name="lf_haa_joint" type="revolute">
    <parent link="trunk"/><child link="lf_hipassembly"/>
    <origin xyz="0.3735 0.207 0" rpy="0 0 0"/><axis xyz="-1 0 0"/>
    <limit lower="-1.221730" upper="0.436332" effort="150" velocity="12"/>
  </joint>
  <joint name="lf_hfe_joint" type="revolute">
    <parent link="lf_hipassembly"/><child link="lf_upperleg"/>
    <origin xyz="0 0 -0.08" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.872665" upper="1.221730" effort="150" velocity="12"/>
  </joint>
  <joint name="lf_kfe_joint" type="revolute">
    <parent link="lf_upperleg"/><child link="lf_lowerleg"/>
    <origin xyz="0 0 -0.35" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.443461" upper="-0.349066" effort="150" velocity="12"/>
  </joint>
  <joint name="lf_foot_joint" type="fixed">
    <parent link="lf_lowerleg"/><child link="lf_foot"/>
    <origin xyz="0 0 -0.346" rpy="0 0 0"/>
  </joint>
  <!-- RF leg -->
  <link name="rf_hipassembly">
    <inertial><origin xyz="0 0 -0.043" rpy="0 0 0"/><mass value="2.93"/>
      <inertia ixx="0.0057" ixy="0" ixz="0" iyy="0.0549" iyz="0" izz="0.0507"/></inertial>
  </link>
  <link name="rf_upperleg">
    <inertial><origin xyz="0 0.026 -0.151" rpy="0 0 0"/><mass value="2.64"/>
      <inertia ixx="0.0281" ixy="0" ixz="0" iyy="0.0272" iyz="0" izz="0.0037"/></inertial>
  </link>
  <link name="rf_lowerleg">
    <inertial><origin xyz="0 0 -0.125" rpy="0 0 0"/><mass value="0.88"/>
      <inertia ixx="0.0123" ixy="0" ixz="0" iyy="0.0126" iyz="0" izz="0.00047"/></inertial>
  </link>
  <link name="rf_foot"/>
  <joint name="rf_haa_joint" type="revolute">
    <parent link="trunk"/><child link="rf_hipassembly"/>
    <origin xyz="0.3735 -0.207 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1.221730" upper="0.436332" effort="150" velocity="12"/>
  </joint>
  <joint name="rf_hfe_joint" type="revolute">
    <parent link="rf_hipassembly"/><child link="rf_upperleg"/>
    <origin xyz="0 0 -0.08" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.872665" upper="1.221730" effort="150" velocity="12"/>
  </joint>
  <joint name="rf_kfe_joint" type="revolute">
    <parent link="rf_upperleg"/><child link="rf_lowerleg"/>
    <origin xyz="0 0 -0.35" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.443461" upper="-0.349066" effort="150" velocity="12"/>
  </joint>
  <joint name="rf_foot_joint" type="fixed">
    <parent link="rf_lowerleg"/><child link="rf_foot"/>
    <origin xyz="0 0 -0.346" rpy="0 0 0"/>
  </joint>
  <!-- LH leg -->
  <link name="lh_hipassembly">
    <inertial><origin xyz="0 0 -0.043" rpy="0 0 0"/><mass value="2.93"/>
      <inertia ixx="0.0057" ixy="0" ixz="0" iyy="0.0549" iyz="0" izz="0.0507"/></inertial>
  </link>
  <link name="lh_upperleg">
    <inertial><origin xyz="0 -0.026 -0.151" rpy="0 0 0"/><mass value="2.64"/>
      <inertia ixx="0.0281" ixy="0" ixz="0" iyy="0.0272" iyz="0" izz="0.0037"/></inertial>
  </link>
  <link name="lh_lowerleg">
    <inertial><origin xyz="0 0 -0.125" rpy="0 0 0"/><mass value="0.88"/>
      <inertia ixx="0.0123" ixy="0" ixz="0" iyy="0.0126" iyz="0" izz="0.00047"/></inertial>
  </link>
  <link name="lh_foot"/>
  <joint name="lh_haa_joint" type="revolute">
    <parent link="trunk"/><child link="lh_hipassembly"/>
    <origin xyz="-0.3735 0.207 0" rpy="0 0 0"/><axis xyz="-1 0 0"/>
    <limit lower="-1.221730" upper="0.436332" effort="150" velocity="12"/>
  </joint>
  <joint name="lh_hfe_joint" type="revolute">
    <parent link="lh_hipassembly"/><child link="lh_upperleg"/>
    <origin xyz="0 0 -0.08" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.221730" upper="0.872665" effort="150" velocity="12"/>
  </joint>
  <joint name="lh_kfe_joint" type="revolute">
    <parent link="lh_upperleg"/><child link="lh_lowerleg"/>
    <origin xyz="0 0 -0.35" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0.349066" upper="2.443461" effort="150" velocity="12"/>
  </joint>
  <joint name="lh_foot_joint" type="fixed">
    <parent link="lh_lowerleg"/><child link="lh_foot"/>
    <origin xyz="0 0 -0.346" rpy="0 0 0"/>
  </joint>
  <!-- RH leg -->
  <link name="rh_hipassembly">
    <inertial><origin xyz="0 0 -0.043" rpy="0 0 0"/><mass value="2.93"/>
      <inertia ixx="0.0057" ixy="0" ixz="0" iyy="0.0549" iyz="0" izz="0.0507"/></inertial>
  </link>
  <link name="rh_upperleg">
    <inertial><origin xyz="0 0.026 -0.151" rpy="0 0 0"/><mass value="2.64"/>
      <inertia ixx="0.0281" ixy="0" ixz="0" iyy="0.0272" iyz="0" izz="0.0037"/></inertial>
  </link>
  <link name="rh_lowerleg">
    <inertial><origin xyz="0 0 -0.125" rpy="0 0 0"/><mass value="0.88"/>
      <inertia ixx="0.0123" ixy="0" ixz="0" iyy="0.0126" iyz="0" izz="0.00047"/></inertial>
  </link>
  <link name="rh_foot"/>
  <joint name="rh_haa_joint" type="revolute">
    <parent link="trunk"/><child link="rh_hipassembly"/>
    <origin xyz="-0.3735 -0.207 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1.221730" upper="0.436332" effort="150" velocity="12"/>
  </joint>
  <joint name="rh_hfe_joint" type="revolute">
    <parent link="rh_hipassembly"/><child link="rh_upperleg"/>
    <origin xyz="0 0 -0.08" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.221730" upper="0.872665" effort="150" velocity="12"/>
  </joint>
  <joint name="rh_kfe_joint" type="revolute">
    <parent link="rh_upperleg"/><child link="rh_lowerleg"/>
    <origin xyz="0 0 -0.35" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0.349066" upper="2.443461" effort="150" velocity="12"/>
  </joint>
  <joint name="rh_foot_joint" type="fixed">
    <parent link="rh_lowerleg"/><child link="rh_foot"/>
    <origin xyz="0 0 -0.346" rpy="0 0 0"/>
  </joint>
  <!-- IMUs (mounts from the CAD; the KVH is mounted upside down and turned by 45 deg) -->
  <link name="imu_kvh1775"/>
  <joint name="imu_kvh1775_joint" type="fixed"><parent link="trunk"/><child link="imu_kvh1775"/>
    <origin xyz="0.316 0 0.089" rpy="3.141592653589793 0 0.7853981633974483"/></joint>
  <link name="imu_gx5"/>
  <joint name="imu_gx5_joint" type="fixed"><parent link="trunk"/><child link="imu_gx5"/>
    <origin xyz="0.270 0 0.097" rpy="0 0 0"/></joint>
</robot>
