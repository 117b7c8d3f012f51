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
from geometry_msgs.msg import PoseStamped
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
    elif len(sys.argv) == 5 and sys.argv[1] == "bench":
        write_bench(sys.argv[2], float(sys.argv[3]), sys.argv[4])
    else:
        sys.stderr.write(__doc__)
        sys.exit(2)
