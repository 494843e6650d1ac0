# The monitor: SQLite recorder, live state, Prometheus exposition, HTTP
# views with the dashboard page compiled in, and the report.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/dashboard.html GAMATR_DASHBOARD_HTML)
configure_file(dashboard.h.in ${CMAKE_CURRENT_BINARY_DIR}/monitor/dashboard.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/dashboard.html)
add_library(gamatr_monitor recorder.cc live.cc http.cc views.cc)
target_include_directories(gamatr_monitor PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(gamatr_monitor PUBLIC gamatr_bus SQLite::SQLite3 nlohmann_json::nlohmann_json)
gamatr_test(monitor_test SOURCES monitor_test.cc LIBS gamatr_monitor LABELS "monitor")
