# The monitor: SQLite recorder, live state (a prometheus-cpp registry), HTTP
# views with the dashboard page compiled in, and the report.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/dashboard.html GAMATR_DASHBOARD_HTML)
configure_file(dashboard.h.in ${CMAKE_CURRENT_BINARY_DIR}/monitor/dashboard.h @ONLY)
# Chart.js from Debian's libjs-chart.js, compiled in: the dashboard needs
# no network at run time. Large: kept in its own header, included by the
# monitor's main only.
find_file(GAMATR_CHARTJS chart.min.js PATHS /usr/share/javascript/chart.js
          NO_DEFAULT_PATH DOC "Chart.js 3 UMD build (libjs-chart.js)")
if(NOT GAMATR_CHARTJS)
  message(FATAL_ERROR "chart.min.js not found: install libjs-chart.js "
                      "(scripts/install-deps.sh) or set GAMATR_CHARTJS")
endif()
file(READ ${GAMATR_CHARTJS} GAMATR_CHARTJS_SOURCE)
string(FIND "${GAMATR_CHARTJS_SOURCE}" ")gamatrjs\"" GAMATR_CHARTJS_CLASH)
if(NOT GAMATR_CHARTJS_CLASH EQUAL -1)
  message(FATAL_ERROR "${GAMATR_CHARTJS} contains the raw-string delimiter")
endif()
configure_file(chartjs.h.in ${CMAKE_CURRENT_BINARY_DIR}/monitor/chartjs.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/dashboard.html ${GAMATR_CHARTJS})
# HTTP: Debian's cpp-httplib (a compiled library; its pkg-config flags
# carry the feature macros it was built with).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPPHTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib>=0.11)
# Metrics registry and exposition: Debian's prometheus-cpp (core only).
pkg_check_modules(PROMETHEUS_CPP REQUIRED IMPORTED_TARGET prometheus-cpp-core>=1.0)
add_library(gamatr_monitor recorder.cc live.cc http.cc http_bench.cc views.cc import.cc
            service.cc)
target_include_directories(gamatr_monitor PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(gamatr_monitor PUBLIC gamatr_bus SQLite::SQLite3 nlohmann_json::nlohmann_json
                      Threads::Threads PRIVATE PkgConfig::CPPHTTPLIB PkgConfig::PROMETHEUS_CPP)
gamatr_test(monitor_test SOURCES monitor_test.cc service_test.cc LIBS gamatr_monitor
            LABELS "monitor")
gamatr_test(http_test SOURCES http_test.cc LIBS gamatr_monitor PkgConfig::CPPHTTPLIB
            LABELS "monitor")
