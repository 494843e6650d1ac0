# Thin service executables: flags, the DDS transport, the runtime logic.
add_executable(gamatr-sim sim/main.cc)
target_link_libraries(gamatr-sim PRIVATE gamatr_runtime_sim CLI11::CLI11)
target_include_directories(gamatr-sim PRIVATE ${PROJECT_SOURCE_DIR})

add_executable(gamatr-learner learner/main.cc)
target_link_libraries(gamatr-learner PRIVATE gamatr_runtime gamatr_config CLI11::CLI11)
target_include_directories(gamatr-learner PRIVATE ${PROJECT_SOURCE_DIR})
target_precompile_headers(gamatr-learner REUSE_FROM gamatr_rl)

add_executable(gamatr-monitor monitor/main.cc)
target_link_libraries(gamatr-monitor PRIVATE gamatr_monitor CLI11::CLI11)
target_include_directories(gamatr-monitor PRIVATE ${PROJECT_SOURCE_DIR})
