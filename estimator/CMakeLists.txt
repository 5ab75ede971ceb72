# tvac_estimator: pure models and estimators (Eigen only; no I/O, no clock).
add_library(tvac_estimator
  thermal_model.cpp
  disturbance_observer.cpp
  sensor_estimator.cpp
  metrics.cpp
  kalman.cpp
  frame_clock.cpp
  registry.cpp
  settings.cpp
  information_bound.cpp
  sensor_offsets.cpp
  envelope.cpp
)
target_include_directories(tvac_estimator PUBLIC ${PROJECT_SOURCE_DIR})
find_package(Threads REQUIRED)  # the smoother's backward pass on two threads, when asked
target_link_libraries(tvac_estimator PUBLIC Eigen3::Eigen PRIVATE Threads::Threads tvac_options)

# tvac_model_io: model files (TOML) <-> ThermalParameters. Kept out of tvac_estimator so that the
# estimator stays free of I/O.
add_library(tvac_model_io io/model_file.cpp)
target_link_libraries(tvac_model_io PUBLIC tvac_estimator tvac_common PRIVATE
                      tvac_options)
tvac_embed(tvac_model_io models ${CMAKE_CURRENT_SOURCE_DIR}/models/table3.toml)
