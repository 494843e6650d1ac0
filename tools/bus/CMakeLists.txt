add_executable(gamatr-bus main.cc)
target_link_libraries(gamatr-bus PRIVATE gamatr_bus CLI11::CLI11)
