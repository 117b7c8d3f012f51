name: tiny
urdf: tiny.urdf
base_link: trunk
legs:
  - name: LF
    foot_frame: lf_foot
  - {name: RH, foot_frame: rh_foot, foot_radius: 0.0}
imus:
  - {name: kvh1775, frame: imu_kvh1775}
nominal_stance:
  LF: [0.1, 0.7, -1.4]
