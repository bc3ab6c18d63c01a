# The ground floor: the camera and sonar measurement models, the person's box, the measurement
# type. Everything else links this; it links nothing of ours.
add_library(camsonar_models camera_model.cc sonar_model.cc box_model.cc)
camsonar_library(camsonar_models models)
# Ceres only for its dual numbers (ceres/jet.h, header-only use).
target_link_libraries(camsonar_models PUBLIC Eigen3::Eigen Ceres::ceres)
