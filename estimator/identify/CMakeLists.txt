# tvac_identify: parameter identification (Ceres Solver). Its own target, so that only the tools
# that identify link Ceres; the estimator itself stays Eigen-only.
find_package(Ceres 2 REQUIRED)
add_library(tvac_identify identify.cpp)
target_include_directories(tvac_identify PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_identify PUBLIC tvac_estimator PRIVATE Ceres::ceres tvac_options)
