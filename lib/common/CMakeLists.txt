add_library(gamatr_common status.cc process.cc)
target_include_directories(gamatr_common PUBLIC ${PROJECT_SOURCE_DIR}/lib)
