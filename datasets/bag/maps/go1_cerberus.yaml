# proprio import map: a Cerberus-style Unitree Go1 bag: sensor_msgs/Imu on /imu and
# sensor_msgs/JointState on /joint_states with the 12 joints in the Unitree SDK order (legs FR, FL,
# RR, RL; hip, thigh, calf each) in position, velocity and effort, and the four foot forces as
# extra effort entries 12..15 (same leg order). Check both orders against your bag's publisher
# (`proprio bag-info`, and one message in `rosbag info` / `rostopic echo -b`) before trusting them.
#   proprio import bag go1.bag --map datasets/bag/maps/go1_cerberus.yaml --robot go1/robot.yaml --out go1/
# Every key: datasets/bag/README.md, "Import a bag".
#
# proprio ships no Go1 robot model: give a robot config (robot.yaml naming a Go1 URDF whose joints
# are FR_hip_joint ... RL_calf_joint, legs FR, FL, RR, RL and an IMU named `imu`) here, relative to
# this file, or with --robot.
robot: {config: go1/robot.yaml}
time: header
imu:
  topic: /imu
  mount: imu                # the robot config's IMU named `imu`
joints:
  topic: /joint_states
  # q, qd, tau: JointState's defaults position[{i}], velocity[{i}], effort[{i}]
  mapping:                  # by index: {i} = source_index
    - {joint: FR_hip_joint, source_index: 0}
    - {joint: FR_thigh_joint, source_index: 1}
    - {joint: FR_calf_joint, source_index: 2}
    - {joint: FL_hip_joint, source_index: 3}
    - {joint: FL_thigh_joint, source_index: 4}
    - {joint: FL_calf_joint, source_index: 5}
    - {joint: RR_hip_joint, source_index: 6}
    - {joint: RR_thigh_joint, source_index: 7}
    - {joint: RR_calf_joint, source_index: 8}
    - {joint: RL_hip_joint, source_index: 9}
    - {joint: RL_thigh_joint, source_index: 10}
    - {joint: RL_calf_joint, source_index: 11}
feet:                       # feet.csv: t, <leg>.force (not read by the estimators)
  # topic: /joint_states    # default: the joints topic
  force: "effort[{i}]"
  legs:                     # every robot leg once; scale: 1 keeps the sensor's units
    - {leg: FR, source_index: 12}
    - {leg: FL, source_index: 13}
    - {leg: RR, source_index: 14}
    - {leg: RL, source_index: 15}
