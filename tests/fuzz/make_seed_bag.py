#!/usr/bin/python3
"""A small bag in the shape the bag fuzzer imports (tests/fuzz/fuzz_readers.cc): four 32x24 rgb8
frames, CameraInfo, tf_static, the sonar array and truth. usage: make_seed_bag.py OUT.bag"""
import sys

import rosbag
import rospy
from geometry_msgs.msg import PointStamped, TransformStamped
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Float64MultiArray
from tf2_msgs.msg import TFMessage

b = rosbag.Bag(sys.argv[1], "w")
t0 = rospy.Time(1000)
info = CameraInfo()
info.header.stamp = t0
info.width, info.height = 32, 24
info.distortion_model = "plumb_bob"
info.D = [0.0] * 5
info.K = [30, 0, 16, 0, 30, 12, 0, 0, 1]
b.write("/camera/camera_info", info, t0)
tf = TFMessage()
ts = TransformStamped()
ts.header.stamp = t0
ts.header.frame_id = "base_link"
ts.child_frame_id = "camera_optical"
ts.transform.rotation.x, ts.transform.rotation.y = -0.5, 0.5
ts.transform.rotation.z, ts.transform.rotation.w = -0.5, 0.5
tf.transforms.append(ts)
b.write("/tf_static", tf, t0)
for k in range(4):
    s = rospy.Time(1000, 100000000 * (k + 1))
    im = Image()
    im.header.stamp = s
    im.width, im.height, im.encoding, im.step = 32, 24, "rgb8", 96
    im.data = bytes((i * 7 + k) % 256 for i in range(96 * 24))
    b.write("/camera/image_raw", im, s)
    a = Float64MultiArray()
    a.data = [0.01, 0.011, float("nan"), 0.012]
    b.write("/sonar/tof", a, s)
    p = PointStamped()
    p.header.stamp = s
    p.point.x, p.point.y, p.point.z = 3.0, 0.1 * k, 0.0
    b.write("/person/position", p, s)
b.close()
