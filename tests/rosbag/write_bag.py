#!/usr/bin/python3
"""Writes a camsonar run as ROS 1 bags with Debian's python3-rosbag: an independent writer for
the import-bag round-trip test (tests/bag_test.cc), which prepares FRAMES (each frame as raw
BGR bytes, NNNNNN.bgr, and as NNNNNN.png) and RIG (camera and sonar numbers, one per line).

usage: write_bag.py RUN FRAMES RIG OUT_PREFIX --images=raw|compressed --sonar=array|range
                    --truth=point|pose|tf [--split=N] [--time_zero=1000]
Writes OUT_PREFIX_0.bag ... OUT_PREFIX_{N-1}.bag, consecutive stretches of the run.
"""
import argparse
import math
import os
import sys

import rosbag
import rospy
from geometry_msgs.msg import PointStamped, PoseStamped, TransformStamped
from sensor_msgs.msg import CameraInfo, CompressedImage, Image, Range
from std_msgs.msg import Float64MultiArray
from tf2_msgs.msg import TFMessage


def stamp(text, zero):
    """A decimal time string plus zero seconds as an exact rospy.Time."""
    whole, _, frac = text.partition(".")
    frac = (frac + "000000000")[:9]
    return rospy.Time(int(whole) + zero, int(frac))


def rows(path):
    with open(path) as f:
        lines = [l.strip() for l in f if l.strip() and not l.startswith("#")]
    return [l.split(",") for l in lines[1:]]


def quaternion(R):
    """(x, y, z, w) of a rotation matrix given as 3 rows."""
    t = R[0][0] + R[1][1] + R[2][2]
    if t > 0:
        s = math.sqrt(t + 1.0) * 2
        return ((R[2][1] - R[1][2]) / s, (R[0][2] - R[2][0]) / s, (R[1][0] - R[0][1]) / s, 0.25 * s)
    if R[0][0] > R[1][1] and R[0][0] > R[2][2]:
        s = math.sqrt(1.0 + R[0][0] - R[1][1] - R[2][2]) * 2
        return (0.25 * s, (R[0][1] + R[1][0]) / s, (R[0][2] + R[2][0]) / s, (R[2][1] - R[1][2]) / s)
    if R[1][1] > R[2][2]:
        s = math.sqrt(1.0 + R[1][1] - R[0][0] - R[2][2]) * 2
        return ((R[0][1] + R[1][0]) / s, 0.25 * s, (R[1][2] + R[2][1]) / s, (R[0][2] - R[2][0]) / s)
    s = math.sqrt(1.0 + R[2][2] - R[0][0] - R[1][1]) * 2
    return ((R[0][2] + R[2][0]) / s, (R[1][2] + R[2][1]) / s, 0.25 * s, (R[1][0] - R[0][1]) / s)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("run")
    p.add_argument("frames")
    p.add_argument("rig")
    p.add_argument("out")
    p.add_argument("--images", choices=["raw", "compressed"], required=True)
    p.add_argument("--sonar", choices=["array", "range"], required=True)
    p.add_argument("--truth", choices=["point", "pose", "tf"], required=True)
    p.add_argument("--split", type=int, default=1)
    p.add_argument("--time_zero", type=int, default=1000)
    a = p.parse_args()
    with open(a.rig) as f:
        v = [float(x) for x in f.read().split()]
    width, height, fx, fy, cx, cy = v[0:6]
    dist = v[6:11]
    R_cam_robot = [v[11:14], v[14:17], v[17:20]]
    t_cam_robot = v[20:23]
    speed = v[23]
    # The camera in the robot frame: R = R_cam_robot^T, t = -R_cam_robot^T t_cam_robot.
    R = [[R_cam_robot[j][i] for j in range(3)] for i in range(3)]
    t = [-sum(R[i][j] * t_cam_robot[j] for j in range(3)) for i in range(3)]

    frames = rows(os.path.join(a.run, "frames.csv"))
    sonar = rows(os.path.join(a.run, "sonar.csv"))
    truth = rows(os.path.join(a.run, "truth.csv"))
    zero = a.time_zero
    end = max(float(frames[-1][1]), float(sonar[-1][0]), float(truth[-1][0]))
    bags = [rosbag.Bag("%s_%d.bag" % (a.out, k), "w") for k in range(a.split)]

    def bag_at(text):
        return bags[min(a.split - 1, int(float(text) / (end + 1e-9) * a.split))]

    first = stamp(frames[0][1], zero)
    info = CameraInfo()
    info.header.stamp = first
    info.header.frame_id = "camera_optical"
    info.width, info.height = int(width), int(height)
    info.distortion_model = "plumb_bob"
    info.D = dist
    info.K = [fx, 0, cx, 0, fy, cy, 0, 0, 1]
    bags[0].write("/camera/camera_info", info, first)
    tf = TFMessage()
    ts = TransformStamped()
    ts.header.stamp = first
    ts.header.frame_id = "base_link"
    ts.child_frame_id = "camera_optical"
    ts.transform.translation.x, ts.transform.translation.y, ts.transform.translation.z = t
    q = quaternion(R)
    (ts.transform.rotation.x, ts.transform.rotation.y, ts.transform.rotation.z,
     ts.transform.rotation.w) = q
    tf.transforms.append(ts)
    bags[0].write("/tf_static", tf, first)

    for index, ft in frames:
        s = stamp(ft, zero)
        name = os.path.join(a.frames, "%06d" % int(index))
        if a.images == "raw":
            m = Image()
            m.header.stamp = s
            m.header.frame_id = "camera_optical"
            m.width, m.height = int(width), int(height)
            with open(name + ".bgr", "rb") as f:
                bgr = f.read()
            rgb = bytearray(bgr)
            rgb[0::3], rgb[2::3] = bgr[2::3], bgr[0::3]
            m.encoding = "rgb8"
            m.step = 3 * int(width)
            m.data = bytes(rgb)
            bag_at(ft).write("/camera/image_raw", m, s)
        else:
            m = CompressedImage()
            m.header.stamp = s
            m.format = "png"
            with open(name + ".png", "rb") as f:
                m.data = f.read()
            bag_at(ft).write("/camera/image_raw/compressed", m, s)

    for r in sonar:
        s = stamp(r[0], zero)
        if a.sonar == "array":
            m = Float64MultiArray()
            m.data = [float(x) for x in r[1:5]]
            bag_at(r[0]).write("/sonar/tof", m, s)
        else:
            for i in range(4):
                m = Range()
                m.header.stamp = s
                m.header.frame_id = "sonar_%d" % (i + 1)
                m.radiation_type = Range.ULTRASOUND
                m.min_range, m.max_range = 0.05, 30.0
                tof = float(r[1 + i])
                m.range = float("inf") if math.isnan(tof) else tof * speed
                bag_at(r[0]).write("/sonar/range_%d" % (i + 1), m, s)

    for r in truth:
        s = stamp(r[0], zero)
        x, y, z = float(r[1]), float(r[2]), float(r[3])
        if a.truth == "point":
            m = PointStamped()
            m.header.stamp = s
            m.header.frame_id = "base_link"
            m.point.x, m.point.y, m.point.z = x, y, z
            bag_at(r[0]).write("/person/position", m, s)
        elif a.truth == "pose":
            m = PoseStamped()
            m.header.stamp = s
            m.header.frame_id = "base_link"
            m.pose.position.x, m.pose.position.y, m.pose.position.z = x, y, z
            m.pose.orientation.w = 1.0
            bag_at(r[0]).write("/person/pose", m, s)
        else:
            m = TFMessage()
            ts = TransformStamped()
            ts.header.stamp = s
            ts.header.frame_id = "base_link"
            ts.child_frame_id = "torso"
            ts.transform.translation.x, ts.transform.translation.y = x, y
            ts.transform.translation.z = z
            ts.transform.rotation.w = 1.0
            m.transforms.append(ts)
            bag_at(r[0]).write("/tf", m, s)
    for b in bags:
        b.close()


if __name__ == "__main__":
    sys.exit(main())
