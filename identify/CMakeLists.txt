# tvac_identify: parameter identification (Ceres Solver) and gain tuning (NLopt). Its own target,
# so that only the tools that identify or tune link them; the estimator itself stays Eigen-only.
find_package(Ceres 2 REQUIRED)
find_package(NLopt 2 REQUIRED)
add_library(tvac_identify identify.cpp tune.cpp)
target_include_directories(tvac_identify PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_identify PUBLIC tvac_estimator PRIVATE Ceres::ceres NLopt::nlopt
                      tvac_options)
