# proprio import map: a bag with sensor_msgs/Imu on /imu and sensor_msgs/JointState on
# /joint_states whose names are HyQ's URDF joint names (lf_haa_joint ... rh_kfe_joint).
#   proprio import bag run.bag --map datasets/bag/maps/imu_jointstate.yaml --out run/
# Every key: datasets/bag/README.md, "Import a bag". Commented lines show defaults or options.
robot: {name: hyq}          # a shipped robot (datasets/robots/<name>); or {config: path/to/robot.yaml},
                            # relative to this file; `--robot` overrides it
time: header                # header: each message's header.stamp; receive: the bag's receive time
# t_origin: auto            # seconds subtracted from every stamp; auto: the earliest stamp's whole second
# gap_factor: 5             # a step longer than 5 x the stream's median step is reported as a gap
# terrain: rigid            # meta.yaml's terrain label of the whole log: rigid | soft | mixed
# description: "..."        # meta.yaml's description; default "imported from <bag file name>"
imu:
  topic: /imu
  mount: kvh1775            # the IMU of the robot config (its pose in the base frame from the URDF);
                            # or position: [x, y, z] and rotation_wxyz: [w, x, y, z] (and name: ...)
  # gyro: angular_velocity  # sensor_msgs/Imu's defaults: a message with x, y, z, an array of 3,
  # acc: linear_acceleration  # or a list of three paths
  # gyro_scale: 1           # multiplies the gyro (e.g. 0.017453292519943295 for deg/s)
  # acc_scale: 1            # multiplies the specific force (e.g. 9.80665 for g)
  # time: header            # overrides the top-level time for this stream
joints:
  topic: /joint_states
  # q: "position[{i}]"      # sensor_msgs/JointState's defaults; {i} is the joint's index in the
  # qd: "velocity[{i}]"     # message (its position in `name`, or source_index)
  # tau: "effort[{i}]"
  # names: name             # the field holding the joint names
  # mapping:                # absent: every robot joint by its own name; else every robot joint once:
  #   - {joint: lf_haa_joint, source_name: LF_HAA, sign: -1, scale: 1, offset: 0, tau_scale: 1}
  #   - {joint: lf_hfe_joint, source_index: 1}
# groundtruth:              # optional: groundtruth.csv (base pose in the world frame, as given)
#   topic: /mocap           # geometry_msgs/PoseStamped, TransformStamped, PoseWithCovarianceStamped
#                           # or nav_msgs/Odometry: position and orientation default by type
#   position: pose.position
#   orientation: pose.orientation   # w x y z
