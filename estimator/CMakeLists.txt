add_library(camsonar_estimator calibration.cc estimate.cc estimator_runs.cc measurement_update.cc ekf.cc ekf_steering_filter.cc rts.cc fixed_lag_smoother.cc batch_smoother.cc crlb.cc)
camsonar_library(camsonar_estimator estimator)
target_link_libraries(camsonar_estimator PUBLIC camsonar_problems)
