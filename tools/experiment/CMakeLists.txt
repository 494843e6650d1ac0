add_executable(gamatr-experiment main.cc grid.cc jobs.cc plots.cc finals.cc
                                 robust.cc)
target_link_libraries(gamatr-experiment PRIVATE gamatr_env gamatr_config
                      gamatr_common CLI11::CLI11)
