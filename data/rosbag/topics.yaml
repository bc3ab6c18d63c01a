%YAML:1.0
# Which topics of a ROS 1 recording make a camsonar run (docs/rosbag.md):
#   camsonar import-bag --bag=run_0.bag --bag=run_1.bag --topics=topics.yaml --out=runs/robot1
image:
  topic: "/camera/image_raw"      # sensor_msgs/Image or sensor_msgs/CompressedImage
  stamp: "header"                 # or "receive" (the bag's record time)
  write_as: "jpeg"                # frames/NNNNNN.jpg; "video": MJPG frames.avi; "png": lossless
camera_info: "/camera/camera_info"
frames:
  robot: "base_link"              # the frame the sonar receivers are given in (run_yaml)
  camera: "camera_optical"        # an optical frame: x right, y down, z forward
sonar:
  topic: "/sonar/tof"             # Float64MultiArray of 4 times of flight [s], NaN: no echo
  # range_topics: [ "/sonar/range_1", "/sonar/range_2", "/sonar/range_3", "/sonar/range_4" ]
  # pair_window_s: 0.02
truth:
  topic: "/person/position"       # PointStamped or PoseStamped in the robot frame
  # frame: "torso"                # or a tf frame, e.g. the OpenNI skeleton tracker's
# time_zero_s: 1600000000         # default: the first message's time, floored to a second
run_yaml: "rig.yaml"              # the sonar array, the person's height (a run.yaml)
# initial_position: "run_yaml"    # default: the truth's first sample when truth is imported
