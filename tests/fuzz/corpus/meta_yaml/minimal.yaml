format_version: 1
robot:
  name: hyq
imu:
  position: [0, 0, 0]
  rotation_wxyz: [1, 0, 0, 0]
terrain: soft
description: "unit-test dataset: \"quoted\" text, a colon: and a \\ backslash"
