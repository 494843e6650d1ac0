# The monitor: SQLite recorder, live state, Prometheus exposition, HTTP
# views with the dashboard page compiled in, and the report.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/dashboard.html GAMATR_DASHBOARD_HTML)
configure_file(dashboard.h.in ${CMAKE_CURRENT_BINARY_DIR}/monitor/dashboard.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/dashboard.html)
# HTTP: Debian's cpp-httplib (a compiled library; its pkg-config flags
# carry the feature macros it was built with).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPPHTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib>=0.11)
add_library(gamatr_monitor recorder.cc live.cc http.cc http_bench.cc views.cc)
target_include_directories(gamatr_monitor PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(gamatr_monitor PUBLIC gamatr_bus SQLite::SQLite3 nlohmann_json::nlohmann_json
                      Threads::Threads PRIVATE PkgConfig::CPPHTTPLIB)
gamatr_test(monitor_test SOURCES monitor_test.cc LIBS gamatr_monitor LABELS "monitor")
gamatr_test(http_test SOURCES http_test.cc LIBS gamatr_monitor PkgConfig::CPPHTTPLIB
            LABELS "monitor")
