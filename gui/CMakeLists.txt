# The operator's window (Qt Widgets + Qt Charts). tvac_gui holds the window so that the tests and
# the redraw benchmark drive the same code as tvac-bench-gui.
find_package(Qt6 REQUIRED COMPONENTS Widgets Charts)
add_library(tvac_gui main_window.cpp campaign_page.cpp instruments_page.cpp run_page.cpp
            review_page.cpp time_chart.cpp bench_worker.cpp lab_page.cpp)
set_target_properties(tvac_gui PROPERTIES AUTOMOC ON)
target_include_directories(tvac_gui PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_gui PUBLIC tvac_reports tvac_bench tvac_lab Qt6::Widgets Qt6::Charts
                      PRIVATE tvac_options)
