add_library(camsonar_sim scene.cc world.cc render.cc acoustics.cc sonar_sim.cc simulate.cc)
camsonar_library(camsonar_sim sim)
target_link_libraries(camsonar_sim PUBLIC camsonar_io opencv_core opencv_imgproc)
