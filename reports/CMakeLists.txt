# tvac_report_data: the report's content from the campaign record, and its JSON (no Qt).
# tvac_reports: the PDF and HTML renderers (QtGui for QPdfWriter/QPainter, QtSvg for the HTML's
# inline plots), and the file writer the CLI and the GUI call.
find_package(Threads REQUIRED)  # the smoother's forward pass beside the record's reading
add_library(tvac_report_data report_data.cpp report_json.cpp document.cpp decimate.cpp
            calibration_report.cpp)
target_include_directories(tvac_report_data PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_report_data PUBLIC tvac_analysis tvac_campaign tvac_record
                      PRIVATE OpenSSL::Crypto nlohmann_json::nlohmann_json Threads::Threads tvac_options)

add_library(tvac_reports plot_painter.cpp render_pdf.cpp render_html.cpp report_writer.cpp)
target_include_directories(tvac_reports PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_reports PUBLIC tvac_report_data
                      PRIVATE Qt6::Gui Qt6::Svg tvac_options)
