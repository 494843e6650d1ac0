add_executable(gamatr-bus main.cc garble.cc bag_cmd.cc)
target_link_libraries(gamatr-bus PRIVATE gamatr_bag CLI11::CLI11)
