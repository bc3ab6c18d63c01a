# Google Benchmark programs: targets are measured here, never in timed unit tests.
find_package(benchmark REQUIRED)

function(camsonar_bench name)
  add_executable(${name} ${name}.cc)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE CAMSONAR_DATA_DIR="${CAMSONAR_DATA_DIR}")
  target_link_libraries(${name} PRIVATE ${ARGN} benchmark::benchmark)
endfunction()

camsonar_bench(sonar_bench camsonar_sonar camsonar_sim)
camsonar_bench(estimator_bench camsonar_estimator camsonar_sim)
camsonar_bench(tracker_bench camsonar_vision camsonar_sim opencv_tracking)
camsonar_bench(bag_bench camsonar_bags opencv_imgproc ${CAMSONAR_ROS_LIBRARIES})
target_include_directories(bag_bench SYSTEM PRIVATE ${CAMSONAR_ROS_INCLUDES})
