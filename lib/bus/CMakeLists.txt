# The message bus: the C++ layer over Cyclone DDS's C API, on the schemas
# of proto/ (gamatr_proto, gamatr_topics).

# Build trees from before proto/ had its own target generated the schemas
# here; this directory is on the include path (bus/loopback_config.h), so a
# stale copy would shadow proto/'s gamatr.pb.h and gamatr_topics.h and mix
# two layouts of the messages in one binary.
file(REMOVE ${CMAKE_CURRENT_BINARY_DIR}/gamatr.pb.h ${CMAKE_CURRENT_BINARY_DIR}/gamatr.pb.cc
     ${CMAKE_CURRENT_BINARY_DIR}/gamatr_topics.h ${CMAKE_CURRENT_BINARY_DIR}/gamatr_topics.c)

# The loopback config is compiled in, so tools need not locate deploy/.
file(READ ${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml GAMATR_LOOPBACK_XML)
configure_file(loopback_config.h.in ${CMAKE_CURRENT_BINARY_DIR}/bus/loopback_config.h @ONLY)

# Cyclone's DDS Security plugins (shipped beside libddsc, not on the loader
# path): their directory is compiled in.
find_path(GAMATR_DDS_SECURITY_PLUGIN_DIR libdds_security_auth.so
          PATHS ${CMAKE_LIBRARY_ARCHITECTURE_DIRS}
                /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian
                /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE} /usr/lib /usr/local/lib
          NO_DEFAULT_PATH)
if(NOT GAMATR_DDS_SECURITY_PLUGIN_DIR)
  message(FATAL_ERROR "Cyclone DDS security plugins (libdds_security_auth.so) not found")
endif()

add_library(gamatr_bus topics.cc qos.cc bus.cc transport.cc dispatch.cc metrics.cc
            security.cc)
target_compile_definitions(gamatr_bus PRIVATE
  GAMATR_DDS_SECURITY_PLUGIN_DIR="${GAMATR_DDS_SECURITY_PLUGIN_DIR}")
target_include_directories(gamatr_bus PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(gamatr_bus PUBLIC gamatr_common gamatr_proto
                      CycloneDDS::ddsc spdlog::spdlog PRIVATE gamatr_topics xxhash)

# Bags (bag.h): recordings of the bus in SQLite files, and their recorder
# and player (bag_io.h).
add_library(gamatr_bag bag.cc bag_io.cc)
target_link_libraries(gamatr_bag PUBLIC gamatr_bus PRIVATE SQLite::SQLite3
                      PkgConfig::ZSTD)

gamatr_test(decode_test SOURCES decode_test.cc dispatch_test.cc metrics_test.cc
            security_test.cc LIBS gamatr_bus)
gamatr_test(bag_test SOURCES bag_test.cc LIBS gamatr_bag SQLite::SQLite3)
gamatr_test(bag_io_test SOURCES bag_io_test.cc LIBS gamatr_bag LABELS "bus")
gamatr_test(bus_test SOURCES bus_test.cc LIBS gamatr_bus LABELS "bus"
            DEFINES GAMATR_BIN_DIR="${GAMATR_BIN_DIR}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml)
gamatr_fuzz(envelope_fuzz SOURCES envelope_fuzz.cc LIBS gamatr_bus)
