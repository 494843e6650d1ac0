add_executable(gamatr-env main.cc)
target_link_libraries(gamatr-env PRIVATE gamatr_env gamatr_config
                      CLI11::CLI11)
