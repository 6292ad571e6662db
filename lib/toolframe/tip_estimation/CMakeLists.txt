#Paper 2's maximum - likelihood tip from 2D detections in many views(docs / tip - estimation.md).
#Ceres only in the.cpp files : it stays a private dependency.
toolframe_add_library(tip_estimation SOURCES estimator.cpp nelder_mead.cpp PUBLIC_DEPS
                          toolframe::core toolframe::camera PRIVATE_DEPS Ceres::ceres)
