add_executable(camsonar main.cc contact_sheet.cc sonar_commands.cc track_command.cc plot.cc tracker_eval.cc front_end.cc)
target_include_directories(camsonar PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(camsonar PRIVATE CAMSONAR_DATA_DIR="${CAMSONAR_DATA_DIR}")
target_link_libraries(camsonar PRIVATE camsonar_sim camsonar_io camsonar_sonar camsonar_estimator camsonar_vision opencv_tracking gflags glog::glog opencv_imgproc
                                       opencv_imgcodecs opencv_videoio)
