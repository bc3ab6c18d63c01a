include(GoogleTest)

add_library(camsonar_test_util INTERFACE)
target_include_directories(camsonar_test_util INTERFACE ${PROJECT_SOURCE_DIR})

function(camsonar_test name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARGN} camsonar_test_util GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE CAMSONAR_DATA_DIR="${CAMSONAR_DATA_DIR}"
                                             CAMSONAR_BINARY="$<TARGET_FILE:camsonar>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

camsonar_test(camera_model_test camsonar_problems opencv_calib3d)
camsonar_test(sonar_model_test camsonar_problems)
camsonar_test(run_format_test camsonar_io)
camsonar_test(mjpeg_avi_writer_test camsonar_io opencv_imgproc)
camsonar_test(simulator_test camsonar_sim)
camsonar_test(cli_test camsonar_io opencv_imgcodecs opencv_imgproc opencv_videoio)
add_dependencies(cli_test camsonar)
camsonar_test(sonar_gpr_test camsonar_sonar camsonar_sim)
if(CAMSONAR_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
camsonar_test(estimator_test camsonar_estimator camsonar_sim)
camsonar_test(problems_test camsonar_problems)
camsonar_test(eval_test camsonar_eval)
camsonar_test(tracker_test camsonar_vision)
camsonar_test(bag_test camsonar_io opencv_imgcodecs)
add_dependencies(bag_test camsonar)
target_compile_definitions(bag_test PRIVATE CAMSONAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
camsonar_test(calibration_test camsonar_estimator camsonar_sim)
add_dependencies(calibration_test camsonar)
camsonar_test(study_test camsonar_eval)
add_dependencies(study_test camsonar)
target_compile_definitions(study_test PRIVATE CAMSONAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The libraries' one-way flow (docs/architecture.md), read from the includes.
add_test(NAME Layers.IncludesFollowTheFlow
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P
                 ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.cmake)

# find_package(camsonar) from an out-of-tree project against a staging install.
add_test(NAME Install.ConsumerBuildsAgainstTheInstalledPackage
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${CMAKE_BINARY_DIR}/consumer-test -DSANITIZE=${CAMSONAR_SANITIZE} -P
                 ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
