cmake_minimum_required(VERSION 3.18)
project(camsonar VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra)
include(GNUInstallDirs)

option(CAMSONAR_BUILD_TESTS "Build the GoogleTest suite and benchmarks" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio tracking objdetect)
find_package(Ceres 2 REQUIRED)
find_package(gflags REQUIRED)
find_package(glog REQUIRED)

# Where the shipped scenes live, so the CLI finds them from the build tree without flags.
set(CAMSONAR_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")

add_subdirectory(models)
add_subdirectory(io)
add_subdirectory(vision)
add_subdirectory(sonar)
add_subdirectory(frontend)
add_subdirectory(problems)
add_subdirectory(estimator)
add_subdirectory(eval)
add_subdirectory(sim)
add_subdirectory(apps)

if(CAMSONAR_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
