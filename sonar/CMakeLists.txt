# The sonar front end: per-receiver GPR models and the localiser.
add_library(camsonar_sonar gaussian_process.cc sonar_gpr_model.cc sonar_localiser.cc)
camsonar_library(camsonar_sonar sonar)
target_link_libraries(camsonar_sonar PUBLIC camsonar_models camsonar_io Ceres::ceres opencv_core)
