add_library(gamatr_common status.cc process.cc blas.cc fields.cc stats.cc robust_stats.cc paths.cc
                          gnuplot.cc
                          csv_rows.cc)
target_include_directories(gamatr_common PUBLIC ${PROJECT_SOURCE_DIR}/lib)
# Position-independent: the Python extension (python/) links it.
set_target_properties(gamatr_common PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(gamatr_common PRIVATE -fno-semantic-interposition)
target_link_libraries(gamatr_common PRIVATE ${CMAKE_DL_LIBS})

gamatr_test(common_test SOURCES blas_test.cc fields_test.cc stats_test.cc robust_stats_test.cc csv_rows_test.cc
                                 process_test.cc paths_test.cc
            LIBS gamatr_common)
