#!/usr/bin/python3
"""Writes the ROS1 bags the proprio::bag tests read, with Debian's python3-rosbag (no ROS install).

  make_bags.py suite OUT_DIR
      OUT_DIR/basic_{none,bz2,lz4}.bag: the same messages (sensor_msgs/Imu, sensor_msgs/JointState,
      geometry_msgs/PoseStamped, nav_msgs/Odometry and a custom Unitree-like LowState built with
      genpy) under each chunk compression, in small chunks; the PoseStamped messages are written
      last, so chunks overlap in time and a reader must merge them.
      OUT_DIR/expected.json: every message in receive-time order (stable in write order) with every
      leaf field as `path -> value`, taken from the messages after a serialize/deserialize round
      trip through genpy (so float32 fields hold their float32 values).
      OUT_DIR/import_mixed.bag, import_cerberus.bag and import_expected.json: bags for
      `proprio import bag` (HyQ joint names with renamed, reordered, signed and scaled joints, a
      duplicated stamp, two messages received out of stamp order, a gap, three ground-truth types,
      broken topics; a Cerberus-style Go1 layout with foot forces after the 12 efforts) and the
      values the import must give, in dataset time (t = stamp - T0).
  make_bags.py dataset DIR OUT.bag
      A proprio dataset's imu.csv and joints.csv as /imu (sensor_msgs/Imu) and /joint_states
      (sensor_msgs/JointState, the CSV's joint names and order), stamped T0 + t, received 0.5 ms
      later.
  make_bags.py seeds OUT_DIR
      OUT_DIR/seed_{none,bz2,lz4}.bag: a few of the suite's messages of every type (each < 20 KB),
      two or three chunks each: the bag fuzzer's seed corpus (tests/fuzz/corpus/bag).
  make_bags.py bench OUT.bag SECONDS COMPRESSION
      IMU and 12-joint JointState at 1 kHz for SECONDS (about 0.9 MB per second of log).
"""
import io
import json
import math
import os
import sys

import genpy
import genpy.dynamic
import rosbag
from geometry_msgs.msg import PoseStamped, TransformStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState

T0 = 1700000000  # receive times and stamps start here (seconds)

LOW_STATE_TEXT = """# A Unitree-like low-level state (test type; not the real unitree_legged_msgs layout)
uint8 LEG_COUNT=4   # a constant: skipped by readers
string NAME=low state # string constants keep the rest of the line
Header header
uint8 levelFlag
uint16 commVersion
byte mode        # byte: int8
char flag        # char: uint8
bool ok
int64 tick
uint64 big
float64 ratio
time stamp2
duration lag
string note
IMU imu
MotorState[20] motorState
int16[4] footForce
int16[] footForceEst
Cartesian[] feet
string[] tags
uint8[] raw
uint32 crc
================================================================================
MSG: std_msgs/Header
uint32 seq
time stamp
string frame_id
================================================================================
MSG: unitree_legged_msgs/IMU
float32[4] quaternion
float32[3] gyroscope
float32[3] accelerometer
int8 temperature
================================================================================
MSG: unitree_legged_msgs/MotorState
uint8 mode
float32 q
float32 dq
float32 tauEst
uint32[2] reserve
================================================================================
MSG: unitree_legged_msgs/Cartesian
float32 x
float32 y
float32 z
"""

JOINTS = ["FR_hip_joint", "FR_thigh_joint", "FR_calf_joint", "FL_hip_joint", "FL_thigh_joint",
          "FL_calf_joint", "RR_hip_joint", "RR_thigh_joint", "RR_calf_joint", "RL_hip_joint",
          "RL_thigh_joint", "RL_calf_joint"]


def stamp(t_ns):
    return genpy.Time(t_ns // 1000000000, t_ns % 1000000000)


def imu_msg(i, t_ns):
    m = Imu()
    m.header.seq = i
    m.header.stamp = stamp(t_ns)
    m.header.frame_id = "imu_link"
    a = 0.001 * i
    m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w = (
        math.sin(a) * 0.1, -0.2 * a, 0.05, math.cos(a))
    m.orientation_covariance = [1e-3 * k for k in range(9)]
    m.angular_velocity.x = 0.01 * i
    m.angular_velocity.y = -0.02 * i
    m.angular_velocity.z = 0.5 + i
    m.angular_velocity_covariance = [2e-3 * k for k in range(9)]
    m.linear_acceleration.x = 0.1 * math.sin(0.3 * i)
    m.linear_acceleration.y = -0.3
    m.linear_acceleration.z = 9.81 + 0.001 * i
    m.linear_acceleration_covariance = [-1.0] + [0.0] * 8
    return m


def joint_msg(i, t_ns):
    m = JointState()
    m.header.seq = i
    m.header.stamp = stamp(t_ns)
    m.header.frame_id = ""
    m.name = list(JOINTS)
    m.position = [0.1 * k + 0.001 * i for k in range(12)]
    m.velocity = [-0.2 * k + 0.01 * i for k in range(12)]
    m.effort = [1.5 * k - 0.003 * i for k in range(12)]
    return m


def pose_msg(i, t_ns):
    m = PoseStamped()
    m.header.seq = i
    m.header.stamp = stamp(t_ns)
    m.header.frame_id = "map"
    m.pose.position.x, m.pose.position.y, m.pose.position.z = 1.0 + i, 2.0 * i, -0.5 * i
    m.pose.orientation.w = 1.0
    m.pose.orientation.z = 1e-3 * i
    return m


def odom_msg(i, t_ns):
    m = Odometry()
    m.header.seq = i
    m.header.stamp = stamp(t_ns)
    m.header.frame_id = "odom"
    m.child_frame_id = "base_link"
    m.pose.pose.position.x = 0.25 * i
    m.pose.pose.orientation.w = 1.0
    m.pose.covariance = [0.1 * i + k for k in range(36)]
    m.twist.twist.linear.x = 0.5
    m.twist.twist.angular.z = -0.01 * i
    m.twist.covariance = [-(0.2 * i + k) for k in range(36)]
    return m


def low_state_msg(classes, i, t_ns):
    m = classes["unitree_legged_msgs/LowState"]()
    m.header.seq = i
    m.header.stamp = stamp(t_ns)
    m.header.frame_id = "trunk"
    m.levelFlag = 0xff
    m.commVersion = 40000 + i
    m.mode = -100 + i
    m.flag = 200 + i
    m.ok = (i % 2) == 0
    m.tick = -(2 ** 40) - i
    m.big = 2 ** 63 + 12345 + i
    m.ratio = 1.0 / (i + 3)
    m.stamp2 = stamp(t_ns + 123)
    m.lag = genpy.Duration(-2, 500000000 + i)
    m.note = "msg %d \u00e9" % i  # UTF-8
    m.imu.quaternion = [1.0, 0.0, 0.0, 0.001 * i]
    m.imu.gyroscope = [0.1 * i, 0.2, -0.3]
    m.imu.accelerometer = [0.0, 0.0, 9.8]
    m.imu.temperature = -5 + i
    motors = []
    for k in range(20):
        ms = classes["unitree_legged_msgs/MotorState"]()
        ms.mode = 10
        ms.q = 0.05 * k + 0.001 * i
        ms.dq = -0.5 * k
        ms.tauEst = 0.25 * k - i
        ms.reserve = [k, 1000000 + i]
        motors.append(ms)
    m.motorState = motors
    m.footForce = [100 * i, -100 * i, 7, -32768]
    m.footForceEst = [k * 3 - i for k in range(i % 5)]
    feet = []
    for k in range(i % 4):
        c = classes["unitree_legged_msgs/Cartesian"]()
        c.x, c.y, c.z = 0.1 * k, -0.1 * k, 0.01 * i
        feet.append(c)
    m.feet = feet
    m.tags = ["t%d" % k for k in range(i % 3)]
    m.raw = bytes([(i + k) % 256 for k in range(i % 7)])
    m.crc = 0xdeadbeef
    return m


def low_state_classes():
    return genpy.dynamic.generate_dynamic("unitree_legged_msgs/LowState", LOW_STATE_TEXT)


def roundtrip(m):
    buf = io.BytesIO()
    m.serialize(buf)
    out = type(m)()
    out.deserialize(buf.getvalue())
    return out


def flatten(value, path, out):
    """Leaves of a genpy message as path -> JSON value (time and duration as [sec, nsec])."""
    if isinstance(value, (genpy.Time, genpy.Duration)):
        out[path] = [value.secs, value.nsecs]
    elif isinstance(value, genpy.Message):
        for name in value.__slots__:
            flatten(getattr(value, name), path + "." + name if path else name, out)
    elif isinstance(value, (bytes, bytearray)):
        for k, b in enumerate(value):
            out["%s[%d]" % (path, k)] = b
        out[path + "#size"] = len(value)
    elif isinstance(value, (list, tuple)):
        for k, v in enumerate(value):
            flatten(v, "%s[%d]" % (path, k), out)
        out[path + "#size"] = len(value)
    elif isinstance(value, bool):
        out[path] = 1 if value else 0
    else:
        out[path] = value


def suite_messages():
    """(topic, receive time ns, message) in write order."""
    low_cls = low_state_classes()
    msgs = []
    for i in range(100):  # IMU 100 Hz, JointState 50 Hz, Odometry 20 Hz, LowState 25 Hz over 1 s
        t = T0 * 10 ** 9 + i * 10 ** 7
        msgs.append(("/imu", t + 1000, imu_msg(i, t)))
        if i % 2 == 0:
            msgs.append(("/joint_states", t + 2000, joint_msg(i // 2, t)))
        if i % 5 == 0:
            msgs.append(("/odom", t + 3000, odom_msg(i // 5, t)))
        if i % 4 == 0:
            msgs.append(("/low_state", t + 4000, low_state_msg(low_cls, i // 4, t)))
    for i in range(10):  # written last, stamped across the whole second: overlapping chunks
        t = T0 * 10 ** 9 + i * 10 ** 8 + 500
        msgs.append(("/pose", t, pose_msg(i, t)))
    return msgs


def write_suite(out_dir):
    msgs = suite_messages()
    os.makedirs(out_dir, exist_ok=True)
    for compression in ("none", "bz2", "lz4"):
        path = "%s/basic_%s.bag" % (out_dir, compression)
        with rosbag.Bag(path + ".tmp", "w", compression=compression, chunk_threshold=4096) as bag:
            for topic, t_ns, m in msgs:
                bag.write(topic, m, t=stamp(t_ns))
        os.replace(path + ".tmp", path)
    write_import_bags(out_dir)
    order = sorted(range(len(msgs)), key=lambda k: (msgs[k][1], k))
    expected = []
    for k in order:
        topic, t_ns, m = msgs[k]
        leaves = {}
        flatten(roundtrip(m), "", leaves)
        expected.append({"topic": topic, "type": m._type, "time": [t_ns // 10 ** 9, t_ns % 10 ** 9],
                         "fields": leaves})
    with open("%s/expected.json.tmp" % out_dir, "w") as f:
        json.dump(expected, f)
    os.replace("%s/expected.json.tmp" % out_dir, "%s/expected.json" % out_dir)


# --- bags for `proprio import bag` -----------------------------------------------------------

HYQ_JOINTS = ["lf_haa_joint", "lf_hfe_joint", "lf_kfe_joint", "rf_haa_joint", "rf_hfe_joint",
              "rf_kfe_joint", "lh_haa_joint", "lh_hfe_joint", "lh_kfe_joint", "rh_haa_joint",
              "rh_hfe_joint", "rh_kfe_joint"]
# Per HyQ joint: (name in the bag, sign, scale, offset, tau_scale); the test's map says the same.
MIXED_SOURCES = {
    "lf_haa_joint": ("LF_HAA", -1.0, 1.0, 0.0, 1.0),
    "lf_hfe_joint": ("LF_HFE", 1.0, 2.0, 0.1, 1.0),
    "lf_kfe_joint": ("LF_KFE", -1.0, 0.5, -0.2, 4.0),
    "rf_haa_joint": ("rf_haa_joint", 1.0, 1.0, 0.0, 1.0),
}
# The bag's name order: shuffled, with one joint the robot lacks.
MIXED_NAME_ORDER = ["rh_kfe_joint", "LF_KFE", "extra_joint", "lh_haa_joint", "LF_HAA", "rf_hfe_joint",
                    "rh_haa_joint", "LF_HFE", "lh_kfe_joint", "rf_kfe_joint", "rh_hfe_joint",
                    "lh_hfe_joint", "rf_haa_joint"]
MIXED_T = 0.25  # first stamp: T0 + 0.25 s
GO1_SDK_JOINTS = JOINTS  # FR, FL, RR, RL; hip, thigh, calf
GO1_FEET = ["FR", "FL", "RR", "RL"]


def source_of(joint):
    return MIXED_SOURCES.get(joint, (joint, 1.0, 1.0, 0.0, 1.0))


def truth_joints(k):
    """q, qd, tau of the 12 robot joints (HyQ or Go1 order by index j) at sample k."""
    return ([0.1 * j + 0.001 * k for j in range(12)], [-0.2 * j + 0.01 * k for j in range(12)],
            [1.5 * j - 0.003 * k for j in range(12)])


def truth_imu(k):
    return [0.01 * k, -0.02 * k, 0.5 + k], [0.1 * math.sin(0.3 * k), -0.3, 9.81 + 0.001 * k]


def make_imu(seq, t_ns, gyro, acc):
    m = Imu()
    m.header.seq = seq
    m.header.stamp = stamp(t_ns)
    m.header.frame_id = "imu_link"
    m.orientation.w = 1.0
    m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = gyro
    m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = acc
    return m


def quat(k):
    a = 0.05 * k
    return [math.cos(a / 2), 0.0, math.sin(a / 2) * 0.6, math.sin(a / 2) * 0.8]  # w x y z, unit


def write_import_bags(out_dir):
    t0 = T0 * 10 ** 9
    expected = {"hyq_joints": HYQ_JOINTS, "go1_joints": GO1_SDK_JOINTS, "go1_feet": GO1_FEET}
    msgs = []  # (topic, receive ns, message)

    # /imu, 100 Hz: k = 0..59 without 30..34 (a gap of 0.06 s); k = 10 published twice (the
    # second copy, with other values, must be dropped); k = 20 and 21 received in swapped order.
    imu_header, imu_receive = [], []
    for k in range(60):
        if 30 <= k < 35:
            continue
        st = t0 + int(round((MIXED_T + 0.01 * k) * 1e9))
        rt = st + 2000000
        if k == 20:
            rt += 10000000 + 500000  # after k = 21
        gyro, acc = truth_imu(k)
        msgs.append(("/imu", rt, make_imu(k, st, gyro, acc)))
        imu_header.append([(st - t0) / 1e9] + gyro + acc)
        imu_receive.append([(rt - t0) / 1e9] + gyro + acc)
        if k == 10:
            rt2 = rt + 1000000
            msgs.append(("/imu", rt2, make_imu(k, st, [9.0, 9.0, 9.0], [9.0, 9.0, 9.0])))
            imu_receive.append([(rt2 - t0) / 1e9, 9.0, 9.0, 9.0, 9.0, 9.0, 9.0])
    expected["mixed_imu_header"] = sorted(imu_header)
    expected["mixed_imu_receive"] = sorted(imu_receive)

    # /joint_states, 50 Hz, the names of MIXED_NAME_ORDER, values by MIXED_SOURCES' transforms.
    joints_rows = []
    for k in range(30):
        st = t0 + int(round((MIXED_T + 0.02 * k) * 1e9))
        q, qd, tau = truth_joints(k)
        m = JointState()
        m.header.seq = k
        m.header.stamp = stamp(st)
        m.name = list(MIXED_NAME_ORDER)
        by_source = {}
        for j, joint in enumerate(HYQ_JOINTS):
            name, sign, scale, offset, tau_scale = source_of(joint)
            by_source[name] = ((q[j] - offset) / (sign * scale), qd[j] / (sign * scale), tau[j] / (sign * tau_scale))
        by_source["extra_joint"] = (7.0, 7.0, 7.0)
        m.position = [by_source[n][0] for n in m.name]
        m.velocity = [by_source[n][1] for n in m.name]
        m.effort = [by_source[n][2] for n in m.name]
        msgs.append(("/joint_states", st + 3000000, m))
        joints_rows.append([(st - t0) / 1e9] + q + qd + tau)
        # The same without efforts (joints.csv needs torques).
        m2 = JointState()
        m2.header = m.header
        m2.name, m2.position, m2.velocity = list(m.name), list(m.position), list(m.velocity)
        msgs.append(("/joint_states_no_effort", st + 3000000, m2))
    expected["mixed_joints"] = joints_rows

    # Ground truth at 10 Hz as PoseStamped, TransformStamped and Odometry.
    gt_rows = []
    for k in range(6):
        st = t0 + int(round((MIXED_T + 0.1 * k) * 1e9))
        p = [1.0 + 0.1 * k, -0.5 * k, 0.6 + 0.01 * k]
        w, x, y, z = quat(k)
        ps = PoseStamped()
        ps.header.stamp = stamp(st)
        ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = p
        ps.pose.orientation.w, ps.pose.orientation.x, ps.pose.orientation.y, ps.pose.orientation.z = w, x, y, z
        msgs.append(("/mocap", st + 1000, ps))
        tf = TransformStamped()
        tf.header.stamp = stamp(st)
        tf.child_frame_id = "trunk"
        tf.transform.translation.x, tf.transform.translation.y, tf.transform.translation.z = p
        tf.transform.rotation.w, tf.transform.rotation.x, tf.transform.rotation.y, tf.transform.rotation.z = w, x, y, z
        msgs.append(("/gt_tf", st + 1000, tf))
        od = Odometry()
        od.header.stamp = stamp(st)
        od.pose.pose.position.x, od.pose.pose.position.y, od.pose.pose.position.z = p
        od.pose.pose.orientation.w, od.pose.pose.orientation.x, od.pose.pose.orientation.y, od.pose.pose.orientation.z = w, x, y, z
        msgs.append(("/gt_odom", st + 1000, od))
        gt_rows.append([(st - t0) / 1e9] + p + [w, x, y, z])
    expected["mixed_groundtruth"] = gt_rows

    # Broken IMU topics: a NaN in message 4; header stamps left at zero.
    for k in range(5):
        st = t0 + int(round((MIXED_T + 0.01 * k) * 1e9))
        gyro, acc = truth_imu(k)
        if k == 3:
            gyro = [0.0, float("nan"), 0.0]
        msgs.append(("/imu_nan", st + 5000, make_imu(k, st, gyro, acc)))
        msgs.append(("/imu_unstamped", st + 5000, make_imu(k, 0, *truth_imu(k))))

    with rosbag.Bag(out_dir + "/import_mixed.bag.tmp", "w", compression="lz4", chunk_threshold=8192) as bag:
        for topic, rt, m in msgs:
            bag.write(topic, m, t=stamp(rt))
    os.replace(out_dir + "/import_mixed.bag.tmp", out_dir + "/import_mixed.bag")

    # Cerberus-style Go1: /imu and /joint_states whose effort has the 12 torques, then the four
    # foot forces (FR, FL, RR, RL); joints in the Unitree SDK order.
    msgs = []
    go1_joints, go1_feet, go1_imu = [], [], []
    for k in range(40):
        st = t0 + int(round((MIXED_T + 0.01 * k) * 1e9))
        gyro, acc = truth_imu(k)
        msgs.append(("/imu", st + 1000, make_imu(k, st, gyro, acc)))
        go1_imu.append([(st - t0) / 1e9] + gyro + acc)
        if k % 2 == 0:
            q, qd, tau = truth_joints(k)
            feet = [100.0 + k, 200.0 - k, 50.0 + 0.5 * k, 0.0 if k < 10 else 80.0]
            m = JointState()
            m.header.stamp = stamp(st)
            m.name = list(GO1_SDK_JOINTS) + [f + "_foot" for f in GO1_FEET]
            m.position = q + [0.0] * 4
            m.velocity = qd + [0.0] * 4
            m.effort = tau + feet
            msgs.append(("/joint_states", st + 2000, m))
            go1_joints.append([(st - t0) / 1e9] + q + qd + tau)
            go1_feet.append([(st - t0) / 1e9] + feet)
    expected["go1_imu"] = go1_imu
    expected["go1_joints_rows"] = go1_joints
    expected["go1_feet_rows"] = go1_feet
    with rosbag.Bag(out_dir + "/import_cerberus.bag.tmp", "w", compression="none") as bag:
        for topic, rt, m in msgs:
            bag.write(topic, m, t=stamp(rt))
    os.replace(out_dir + "/import_cerberus.bag.tmp", out_dir + "/import_cerberus.bag")

    with open(out_dir + "/import_expected.json.tmp", "w") as f:
        json.dump(expected, f)
    os.replace(out_dir + "/import_expected.json.tmp", out_dir + "/import_expected.json")


def read_csv(path):
    with open(path) as f:
        lines = f.read().lstrip("\ufeff").splitlines()
    header = lines[0].split(",")
    return header, [[float(x) for x in line.split(",")] for line in lines[1:] if line]


def write_from_dataset(dataset_dir, out_path):
    """imu.csv and joints.csv of a proprio dataset as /imu and /joint_states."""
    t0 = T0 * 10 ** 9
    ih, imu = read_csv(dataset_dir + "/imu.csv")
    jh, joints = read_csv(dataset_dir + "/joints.csv")
    names = [c[:-2] for c in jh if c.endswith(".q")]
    col = {c: i for i, c in enumerate(jh)}
    icol = {c: i for i, c in enumerate(ih)}
    msgs = []
    for k, r in enumerate(imu):
        st = t0 + int(round(r[icol["t"]] * 1e9))
        gyro = [r[icol["gyro_x"]], r[icol["gyro_y"]], r[icol["gyro_z"]]]
        acc = [r[icol["acc_x"]], r[icol["acc_y"]], r[icol["acc_z"]]]
        msgs.append(("/imu", st + 500000, make_imu(k, st, gyro, acc)))
    for k, r in enumerate(joints):
        st = t0 + int(round(r[col["t"]] * 1e9))
        m = JointState()
        m.header.seq = k
        m.header.stamp = stamp(st)
        m.name = list(names)
        m.position = [r[col[n + ".q"]] for n in names]
        m.velocity = [r[col[n + ".qd"]] for n in names]
        m.effort = [r[col[n + ".tau"]] for n in names]
        msgs.append(("/joint_states", st + 500000, m))
    msgs.sort(key=lambda x: x[1])
    with rosbag.Bag(out_path + ".tmp", "w", compression="lz4") as bag:
        for topic, rt, m in msgs:
            bag.write(topic, m, t=stamp(rt))
    os.replace(out_path + ".tmp", out_path)


def write_seeds(out_dir):
    msgs = suite_messages()
    first = {}
    for m in msgs:
        first.setdefault(m[0], []).append(m)
    # Each < 20 KB: the definitions are written once per chunk. Two chunks each, the second
    # overlapping the first in time (its message written last, stamped earlier).
    sets = {"none": [first["/imu"][0], first["/joint_states"][0], first["/imu"][1], first["/pose"][0]],
            "bz2": [first["/odom"][0], first["/imu"][0], first["/odom"][1]],
            "lz4": [first["/low_state"][0], first["/low_state"][1], first["/imu"][2]]}
    os.makedirs(out_dir, exist_ok=True)
    for compression, keep in sets.items():
        path = "%s/seed_%s.bag" % (out_dir, compression)
        with rosbag.Bag(path + ".tmp", "w", compression=compression, chunk_threshold=2048) as bag:
            for topic, t_ns, m in keep:
                bag.write(topic, m, t=stamp(t_ns))
        os.replace(path + ".tmp", path)


def write_bench(path, seconds, compression):
    with rosbag.Bag(path, "w", compression=compression) as bag:
        n = int(seconds * 1000)
        for i in range(n):
            t = T0 * 10 ** 9 + i * 10 ** 6
            bag.write("/imu", imu_msg(i, t), t=stamp(t + 1000))
            bag.write("/joint_states", joint_msg(i, t), t=stamp(t + 2000))


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "suite":
        write_suite(sys.argv[2])
    elif len(sys.argv) == 4 and sys.argv[1] == "dataset":
        write_from_dataset(sys.argv[2], sys.argv[3])
    elif len(sys.argv) == 3 and sys.argv[1] == "seeds":
        write_seeds(sys.argv[2])
    elif len(sys.argv) == 5 and sys.argv[1] == "bench":
        write_bench(sys.argv[2], float(sys.argv[3]), sys.argv[4])
    else:
        sys.stderr.write(__doc__)
        sys.exit(2)
