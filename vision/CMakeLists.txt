add_library(camsonar_vision camera_model.cc)
target_include_directories(camsonar_vision PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(camsonar_vision PUBLIC Eigen3::Eigen Ceres::ceres)
