add_library(camsonar_sonar sonar_model.cc)
target_include_directories(camsonar_sonar PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(camsonar_sonar PUBLIC Eigen3::Eigen Ceres::ceres)
