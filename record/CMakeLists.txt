# tvac_record: the run record, and the only code that knows SQL (docs/record.md): schema and
# migrations, the sample columns (one table), the writer (one per record, locked), a typed
# reader, the CSV export.
add_library(tvac_record schema.cpp sample_columns.cpp statement.cpp lock.cpp writer.cpp reader.cpp
            export.cpp)
target_include_directories(tvac_record PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tvac_record PUBLIC tvac_common tvac_estimator
                      PRIVATE SQLite::SQLite3 tvac_options)
