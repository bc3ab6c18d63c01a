cmake_minimum_required(VERSION 3.18)
project(camsonar VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra)
# scripts/test.sh --sanitize: the whole suite under AddressSanitizer and UBSan (build-asan/).
option(CAMSONAR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# scripts/fuzz.sh: every library instrumented for libFuzzer (clang only), and tests/fuzz built.
option(CAMSONAR_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
if(CAMSONAR_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CAMSONAR_FUZZ needs clang++ (CMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()
if(CAMSONAR_SANITIZE OR CAMSONAR_FUZZ)
  # Eigen assumes malloc is not 16-byte aligned under AddressSanitizer and then frees with its
  # own offset; Debian's Ceres, built without it, hands us matrices from plain malloc. Both sides
  # must agree: glibc's (and ASan's) malloc is 16-byte aligned on x86-64.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
if(CAMSONAR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g -O1)
  add_link_options(-fsanitize=address,undefined)
endif()
include(GNUInstallDirs)

option(CAMSONAR_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CAMSONAR_BUILD_BENCHMARKS "Build the Google Benchmark programs (tests/bench)" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio tracking objdetect)
find_package(Ceres 2 REQUIRED)
find_package(gflags REQUIRED)
find_package(glog REQUIRED)

# Where the shipped scenes live, so the CLI finds them from the build tree without flags.
set(CAMSONAR_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")

# One library per folder, exported as camsonar::<folder>: headers are included as
# "<folder>/<name>.h" from the source tree and from include/camsonar when installed.
function(camsonar_library target folder)
  target_include_directories(
    ${target} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                     $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/camsonar>)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${folder} POSITION_INDEPENDENT_CODE ON)
  add_library(camsonar::${folder} ALIAS ${target})
  install(TARGETS ${target} EXPORT camsonarTargets
          ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}" COMPONENT dev
          LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}" COMPONENT dev)
  install(DIRECTORY "${PROJECT_SOURCE_DIR}/${folder}/"
          DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/camsonar/${folder}" COMPONENT dev
          FILES_MATCHING PATTERN "*.h" PATTERN "tools" EXCLUDE)
endfunction()

add_subdirectory(models)
add_subdirectory(io)
add_subdirectory(bags)
add_subdirectory(vision)
add_subdirectory(sonar)
add_subdirectory(frontend)
add_subdirectory(problems)
add_subdirectory(estimator)
add_subdirectory(eval)
add_subdirectory(sim)
add_subdirectory(apps)

# find_package(camsonar): the exported targets and the dependencies they need.
include(CMakePackageConfigHelpers)
set(CAMSONAR_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/camsonar")
install(EXPORT camsonarTargets NAMESPACE camsonar:: DESTINATION "${CAMSONAR_CMAKE_DIR}"
        COMPONENT dev)
configure_package_config_file(cmake/camsonarConfig.cmake.in
                              "${CMAKE_BINARY_DIR}/camsonarConfig.cmake"
                              INSTALL_DESTINATION "${CAMSONAR_CMAKE_DIR}")
write_basic_package_version_file("${CMAKE_BINARY_DIR}/camsonarConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_BINARY_DIR}/camsonarConfig.cmake"
              "${CMAKE_BINARY_DIR}/camsonarConfigVersion.cmake"
        DESTINATION "${CAMSONAR_CMAKE_DIR}" COMPONENT dev)

# Debian packages (cpack -G DEB, scripts/check-deb.sh): camsonar (the CLI, scenes, sonar model,
# Color Names table; dependencies from dpkg-shlibdeps) and camsonar-dev (headers, static
# libraries, CMake package; it depends on the -dev packages the headers include).
set(CPACK_PACKAGE_NAME camsonar)
set(CPACK_PACKAGE_CONTACT "camsonar developers <camsonar@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "3-D tracking of a person around a mobile robot from a monocular camera and ultrasound")
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime dev)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME camsonar)
set(CPACK_DEBIAN_DEV_PACKAGE_NAME camsonar-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS
    "camsonar (= ${PROJECT_VERSION}), libceres-dev, libeigen3-dev, libopencv-dev, libopencv-contrib-dev")
include(CPack)

if(CAMSONAR_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(CAMSONAR_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
