add_library(camsonar_io calibration_file.cc csv.cc frame_reader.cc input_file.cc measurement_log.cc mjpeg_avi_writer.cc output_guard.cc run.cc
                        run_summary.cc
                        sweep.cc)
camsonar_library(camsonar_io io)
target_link_libraries(camsonar_io PUBLIC camsonar_models opencv_core opencv_imgcodecs
                                         opencv_videoio)
