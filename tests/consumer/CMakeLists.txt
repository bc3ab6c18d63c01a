# An out-of-tree project that uses the installed camsonar as a lab's own code would: the test
# suite installs camsonar into a staging prefix and builds this against it
# (tests/run_consumer.cmake).
cmake_minimum_required(VERSION 3.18)
project(camsonar_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(camsonar 0.1 REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE camsonar::estimator)
