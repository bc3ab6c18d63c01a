# The Color Names table is extracted from the installed OpenCV contrib library at build time and
# its SHA-256 verified; the repository carries no copy of it.
get_target_property(CAMSONAR_OPENCV_TRACKING_LIB opencv_tracking IMPORTED_LOCATION_RELEASE)
if(NOT CAMSONAR_OPENCV_TRACKING_LIB)
  get_target_property(CAMSONAR_OPENCV_TRACKING_LIB opencv_tracking LOCATION)
endif()
get_filename_component(CAMSONAR_OPENCV_TRACKING_LIB "${CAMSONAR_OPENCV_TRACKING_LIB}" REALPATH)
set(CAMSONAR_CN_TABLE "${CMAKE_BINARY_DIR}/generated/color_names_w2crs.bin")
set(CAMSONAR_CN_SHA256 "e6a0a45f68cf5880d018f9e2f82dff180e992296d335b0fa8eb253b9db403ec0")
add_executable(extract_color_names tools/extract_color_names.cc)
add_custom_command(
  OUTPUT "${CAMSONAR_CN_TABLE}"
  COMMAND ${CMAKE_COMMAND} -E make_directory "${CMAKE_BINARY_DIR}/generated"
  COMMAND extract_color_names "${CAMSONAR_OPENCV_TRACKING_LIB}" "${CAMSONAR_CN_TABLE}"
  COMMAND ${CMAKE_COMMAND} -DTABLE=${CAMSONAR_CN_TABLE} -DEXPECTED=${CAMSONAR_CN_SHA256} -P
          "${PROJECT_SOURCE_DIR}/cmake/VerifyColorNames.cmake"
  DEPENDS extract_color_names "${CAMSONAR_OPENCV_TRACKING_LIB}" "${PROJECT_SOURCE_DIR}/cmake/VerifyColorNames.cmake"
  COMMENT "Extracting the Color Names table from ${CAMSONAR_OPENCV_TRACKING_LIB}")
add_custom_target(color_names_table DEPENDS "${CAMSONAR_CN_TABLE}")

# The tracker front end: features, KCF with PCE, DSST scale, re-detection.
add_library(camsonar_vision features.cc kcf_tracker.cc)
add_dependencies(camsonar_vision color_names_table)
# Lets GCC vectorise the per-pixel gradient loops (sqrt without errno, selects evaluated
# unconditionally); neither changes a finite result, unlike -ffast-math.
set_source_files_properties(features.cc PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
camsonar_library(camsonar_vision vision)
target_compile_definitions(
  camsonar_vision PRIVATE CAMSONAR_CN_TABLE="${CAMSONAR_CN_TABLE}"
  CAMSONAR_INSTALLED_CN_TABLE="${CMAKE_INSTALL_FULL_DATADIR}/camsonar/color_names_w2crs.bin")
install(FILES "${CAMSONAR_CN_TABLE}" DESTINATION "${CMAKE_INSTALL_DATADIR}/camsonar" COMPONENT runtime)
target_link_libraries(camsonar_vision PUBLIC camsonar_models camsonar_io opencv_core opencv_imgproc
                      opencv_objdetect)
