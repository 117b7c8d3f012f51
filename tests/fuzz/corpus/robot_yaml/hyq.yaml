# HyQ robot config for proprio: which URDF links are feet and IMUs. Legs in log order.
name: hyq
urdf: hyq.urdf
base_link: trunk
legs:
  - {name: LF, foot_frame: lf_foot, foot_radius: 0.02}
  - {name: RF, foot_frame: rf_foot, foot_radius: 0.02}
  - {name: LH, foot_frame: lh_foot, foot_radius: 0.02}
  - {name: RH, foot_frame: rh_foot, foot_radius: 0.02}
imus:
  - {name: kvh1775, frame: imu_kvh1775}
  - {name: gx5, frame: imu_gx5}
# Nominal stance used by `proprio robot-info` and the simulator (rad, per leg HAA, HFE, KFE).
nominal_stance:
  LF: [0.0, 0.7, -1.4]
  RF: [0.0, 0.7, -1.4]
  LH: [0.0, -0.7, 1.4]
  RH: [0.0, -0.7, 1.4]
