add_executable(gamatr-bus main.cc garble.cc)
target_link_libraries(gamatr-bus PRIVATE gamatr_bus CLI11::CLI11)
