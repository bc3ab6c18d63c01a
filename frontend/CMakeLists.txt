# The closed loop between the sensors' front ends and the estimators: tracker + localiser, the
# pixel prior, the camera measurement. It defines the SteeringFilter it is steered by and
# implements none (estimator/ does).
add_library(camsonar_frontend front_end.cc pixel_prior.cc standing_registration.cc)
camsonar_library(camsonar_frontend frontend)
target_link_libraries(camsonar_frontend PUBLIC camsonar_vision camsonar_sonar camsonar_io
                                               camsonar_models)
