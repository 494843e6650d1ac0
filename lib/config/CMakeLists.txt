add_library(gamatr_config config.cc)
target_link_libraries(gamatr_config PUBLIC gamatr_common PRIVATE yaml-cpp)
gamatr_test(config_test SOURCES config_test.cc LIBS gamatr_config)
gamatr_fuzz(config_fuzz SOURCES config_fuzz.cc LIBS gamatr_config gamatr_env)
