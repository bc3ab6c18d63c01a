# libFuzzer targets, one per reader of untrusted input (scripts/fuzz.sh). Built only with
# -DCAMSONAR_FUZZ=ON and clang, which then instruments every library too.
set(CAMSONAR_FUZZ_READERS
    run_yaml frames_csv sonar_csv truth_csv sweep_csv measurement_log scene sonar_model
    tracker_options mot otb topics_yaml bag study_spec calibration)
foreach(reader ${CAMSONAR_FUZZ_READERS})
  add_executable(fuzz_${reader} fuzz_readers.cc)
  target_compile_definitions(fuzz_${reader} PRIVATE CAMSONAR_FUZZ_READER="${reader}")
  target_link_libraries(fuzz_${reader} PRIVATE camsonar_bags camsonar_eval camsonar_sim)
  target_link_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer)
endforeach()
