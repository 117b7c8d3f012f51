format_version: 1
robot: {name: hyq}
imu: {position: [.nan, 1e999, 0], rotation_wxyz: [1, 0, 0, 0]}
terrain: rigid
foot_segments: {LF: [{t_begin: 0, t_end: 1, label: rigid}], LF: []}
