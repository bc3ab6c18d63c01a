# The sonar front end: per-receiver GPR models and the localiser.
add_library(camsonar_sonar gaussian_process.cc sonar_gpr_model.cc sonar_localiser.cc)
target_include_directories(camsonar_sonar PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(camsonar_sonar PUBLIC camsonar_models camsonar_io Ceres::ceres opencv_core)
