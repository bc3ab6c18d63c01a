add_executable(camsonar main.cc closed_loop.cc calibrate_command.cc sonar_commands.cc study_command.cc track_command.cc tracker_eval.cc)
target_include_directories(camsonar PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(
  camsonar PRIVATE CAMSONAR_DATA_DIR="${CAMSONAR_DATA_DIR}"
  CAMSONAR_INSTALLED_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/camsonar/data")
target_link_libraries(camsonar PRIVATE camsonar_bags camsonar_eval camsonar_sim gflags glog::glog opencv_imgproc
                                       opencv_imgcodecs opencv_videoio)
install(TARGETS camsonar RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}" COMPONENT runtime)
install(DIRECTORY "${PROJECT_SOURCE_DIR}/data/scenes" "${PROJECT_SOURCE_DIR}/data/sonar"
                  "${PROJECT_SOURCE_DIR}/data/studies"
        DESTINATION "${CMAKE_INSTALL_DATADIR}/camsonar/data" COMPONENT runtime)
