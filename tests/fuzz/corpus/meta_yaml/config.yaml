format_version: 1
robot: {config: robot/robot.yaml}
imu:
  position: [0.316, 0.0, 0.089]
  rotation_wxyz: [6.123233995736766e-17, 0.9238795325112867, 0.3826834323650898, 2.3432602026631496e-17]
terrain: rigid
