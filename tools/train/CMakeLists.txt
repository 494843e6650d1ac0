add_executable(gamatr-train main.cc)
target_link_libraries(gamatr-train PRIVATE gamatr_rl gamatr_config CLI11::CLI11)
target_precompile_headers(gamatr-train REUSE_FROM gamatr_rl)
