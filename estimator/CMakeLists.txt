add_library(camsonar_estimator estimate.cc ekf.cc tracking_prior.cc rts.cc fixed_lag_smoother.cc batch_smoother.cc crlb.cc)
target_include_directories(camsonar_estimator PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(camsonar_estimator PUBLIC camsonar_problems)
