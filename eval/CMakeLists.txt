# Evaluation and reports: truth at a time, metrics of estimators, sonar fixes and trackers,
# sequences (our runs and OTB), long logs tracked in bounded memory, OpenCV's trackers as peers, the paper's Table 1, plots, the
# pipeline's options file. Apps call it; it calls everything below.
add_library(camsonar_eval
  calibration_report.cc contact_sheet.cc estimator_metrics.cc front_end_metrics.cc mot.cc paper_table1.cc peer_trackers.cc study.cc
  pipeline_options.cc plot.cc sequence.cc streaming_track.cc track_report.cc tracker_metrics.cc
  tracker_report.cc truth.cc)
camsonar_library(camsonar_eval eval)
target_link_libraries(camsonar_eval PUBLIC camsonar_estimator camsonar_frontend camsonar_io
                                           opencv_tracking opencv_imgproc opencv_imgcodecs
                                           opencv_videoio)
