add_library(camsonar_problems sensor_models.cc trajectory_problem.cc)
target_include_directories(camsonar_problems PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(camsonar_problems PUBLIC camsonar_models Ceres::ceres)
