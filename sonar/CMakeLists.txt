add_library(camsonar_sonar sonar_model.cc)
target_include_directories(camsonar_sonar PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(camsonar_sonar PUBLIC Eigen3::Eigen Ceres::ceres)

# The sonar front end: per-receiver GPR models and the localiser. Separate from the model above
# so that everything that only needs h_U stays free of it.
add_library(camsonar_sonar_localiser gaussian_process.cc sonar_gpr_model.cc sonar_localiser.cc)
target_include_directories(camsonar_sonar_localiser PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(camsonar_sonar_localiser PUBLIC camsonar_sonar camsonar_io Ceres::ceres opencv_core)
