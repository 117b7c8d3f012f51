format_version: 1
robot: {name: hyq}
imu:
  name: kvh1775
  position: [0.316, 0.0, 0.089]
  rotation_wxyz: [1, 0, 0, 0]
terrain: mixed
segments:
  - {t_begin: 0.0, t_end: 10.0, label: rigid}
  - {t_begin: 10.0, t_end: 20.0, label: soft, name: "foam_slow", law: "hunt_crossley_slow",
     stiffness: 41250, damping: 18750, exponent: 1.5, recovery_tau_s: 0.4}
foot_segments:
  LF:
    - {t_begin: 0.0, t_end: 10.3, label: rigid, name: "rigid"}
    - {t_begin: 10.3, t_end: 20.0, label: soft, name: "foam_slow"}
description: "trot on foam, 0.3 m/s"
source:
  generator: proprio simulate
  seed: "42"
