# ROS 1 recordings: topics.yaml, bags imported into the run format and estimates exported back.
# Debian's rosbag_storage and message headers; their CMake configs pull in ROS 2's ament (and a
# Python module for it), so the libraries and include folders are found directly.
find_library(CAMSONAR_ROSBAG_STORAGE rosbag_storage REQUIRED)
find_library(CAMSONAR_ROSCPP_SERIALIZATION roscpp_serialization REQUIRED)
find_library(CAMSONAR_ROSTIME rostime REQUIRED)
find_library(CAMSONAR_CPP_COMMON cpp_common REQUIRED)
find_library(CAMSONAR_CONSOLE_BRIDGE console_bridge REQUIRED)
find_path(CAMSONAR_ROSBAG_INCLUDE rosbag/bag.h REQUIRED)
find_path(CAMSONAR_SENSOR_MSGS_INCLUDE sensor_msgs/Image.h REQUIRED)
find_path(CAMSONAR_TF2_MSGS_INCLUDE tf2_msgs/TFMessage.h REQUIRED)
# rosbag/bag.h includes pluginlib, which includes class_loader and ROS 2's utilities.
set(CAMSONAR_ROS_INCLUDES ${CAMSONAR_ROSBAG_INCLUDE})
foreach(sub pluginlib class_loader rcutils rcpputils ament_index_cpp)
  list(APPEND CAMSONAR_ROS_INCLUDES ${CAMSONAR_ROSBAG_INCLUDE}/${sub})
endforeach()

# For programs that write bags themselves (tests/bench/bag_bench.cc).
set(CAMSONAR_ROS_INCLUDES ${CAMSONAR_ROS_INCLUDES} PARENT_SCOPE)
set(CAMSONAR_ROS_LIBRARIES ${CAMSONAR_ROSBAG_STORAGE} ${CAMSONAR_ROSCPP_SERIALIZATION}
                           ${CAMSONAR_ROSTIME} ${CAMSONAR_CPP_COMMON} ${CAMSONAR_CONSOLE_BRIDGE}
    PARENT_SCOPE)

add_library(camsonar_bags bag_topics.cc export_bag.cc import_bag.cc)
camsonar_library(camsonar_bags bags)
target_include_directories(camsonar_bags SYSTEM PRIVATE ${CAMSONAR_ROS_INCLUDES})
target_link_libraries(camsonar_bags PUBLIC camsonar_io
                                    PRIVATE ${CAMSONAR_ROSBAG_STORAGE}
                                            ${CAMSONAR_ROSCPP_SERIALIZATION} ${CAMSONAR_ROSTIME}
                                            ${CAMSONAR_CPP_COMMON} ${CAMSONAR_CONSOLE_BRIDGE}
                                            opencv_imgproc opencv_imgcodecs opencv_videoio)
