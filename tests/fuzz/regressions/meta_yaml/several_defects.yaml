format_version: 1
robot: {name: hyq, config: r.yaml}
imu: {position: [0, 0], rotation_wxyz: [2, 0, 0, 0]}
terrain: mixed
segments:
  - {t_begin: 1.0, t_end: 0.5, label: soft}
