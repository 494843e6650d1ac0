# Tests of whole tools and processes (unit tests live beside their code).
add_test(NAME gamatr_env_cli
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/env_cli_test.sh)
set_tests_properties(gamatr_env_cli PROPERTIES LABELS "cli" TIMEOUT 120)
add_test(NAME gamatr_train_cli
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/train_cli_test.sh)
set_tests_properties(gamatr_train_cli PROPERTIES LABELS "cli" TIMEOUT 300)
add_test(NAME gamatr_experiment_cli
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/experiment_test.sh)
# experiment_test.sh (a grid, a kill and resume, a report) and the
# bad-input corpus take up to 2 min each in Release on 2 shared cores and
# 2.5-3 x that under ASan: the timeouts only catch a hang, with room for
# slow machines.
set_tests_properties(gamatr_experiment_cli PROPERTIES LABELS "cli" TIMEOUT 900)
add_test(NAME bad_input_corpus
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_input_test.sh)
set_tests_properties(bad_input_corpus PROPERTIES LABELS "cli" TIMEOUT 900)
add_test(NAME gamatr_bus_cli
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/bus_cli_test.sh)
set_tests_properties(gamatr_bus_cli PROPERTIES LABELS "cli;bus" TIMEOUT 180)
add_test(NAME bag_record_play
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/bag_test.sh)
set_tests_properties(bag_record_play PROPERTIES LABELS "integration;bus" TIMEOUT 300)
foreach(t one_worker join kill_sim kill_learner bit_exact bit_exact_windows
          bit_exact_groups bit_exact_pipelined kill_sim_windows)
  add_test(NAME runtime_${t}
           COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                   bash ${CMAKE_CURRENT_SOURCE_DIR}/runtime_test.sh ${t})
  set_tests_properties(runtime_${t} PROPERTIES LABELS "integration" TIMEOUT 300)
endforeach()
add_test(NAME launch_supervision
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/launch_test.sh)
set_tests_properties(launch_supervision PROPERTIES LABELS "integration" TIMEOUT 400)
add_test(NAME garble_live
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/garble_test.sh)
set_tests_properties(garble_live PROPERTIES LABELS "integration" TIMEOUT 300)
add_test(NAME dds_security
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/security_test.sh)
set_tests_properties(dds_security PROPERTIES LABELS "security;integration" TIMEOUT 300)
add_test(NAME monitor_prometheus
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/prometheus_test.sh)
set_tests_properties(monitor_prometheus PROPERTIES LABELS "monitor;integration" TIMEOUT 300)
add_test(NAME chaos_soak
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/chaos_test.sh)
set_tests_properties(chaos_soak PROPERTIES LABELS "chaos" TIMEOUT 400)
# The same with a standby learner: learner kills are failovers.
add_test(NAME chaos_failover
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR} STANDBY=1
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/chaos_test.sh)
set_tests_properties(chaos_failover PROPERTIES LABELS "chaos" TIMEOUT 400)
add_test(NAME compose_two_workers
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 GAMATR_COMPOSE_FAILOVER=1
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/compose_test.sh)
set_tests_properties(compose_two_workers PROPERTIES LABELS "compose" TIMEOUT 900 RUN_SERIAL TRUE)
add_test(NAME compose_bridge
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 GAMATR_COMPOSE_FILE=deploy/docker-compose.bridge.yml
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/compose_test.sh)
set_tests_properties(compose_bridge PROPERTIES LABELS "compose" TIMEOUT 900 RUN_SERIAL TRUE)
add_test(NAME k8s_podman_play
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/k8s_test.sh)
# After the compose test, which builds the Debian base image it reuses.
set_tests_properties(k8s_podman_play PROPERTIES LABELS "compose;k8s" TIMEOUT 600
                     RUN_SERIAL TRUE DEPENDS compose_two_workers)
foreach(t sigkill dashboard)
  add_test(NAME monitor_${t}
           COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                   GAMATR_ARTIFACTS=${CMAKE_BINARY_DIR}/test-artifacts
                   bash ${CMAKE_CURRENT_SOURCE_DIR}/monitor_test.sh ${t})
  set_tests_properties(monitor_${t} PROPERTIES LABELS "monitor;integration" TIMEOUT 300)
endforeach()
add_test(NAME multihost_namespaces
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/multihost_test.sh)
set_tests_properties(multihost_namespaces PROPERTIES LABELS "multihost" TIMEOUT 600
                     SKIP_RETURN_CODE 77)
add_test(NAME disk_full
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/disk_test.sh)
set_tests_properties(disk_full PROPERTIES LABELS "disk;integration" TIMEOUT 900
                     SKIP_RETURN_CODE 77)
add_test(NAME partition_heal
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/partition_test.sh)
set_tests_properties(partition_heal PROPERTIES LABELS "netfault;multihost" TIMEOUT 900
                     SKIP_RETURN_CODE 77)
add_test(NAME netfault_namespaces
         COMMAND ${CMAKE_COMMAND} -E env GAMATR_BIN=${GAMATR_BIN_DIR}
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/netfault_test.sh)
set_tests_properties(netfault_namespaces PROPERTIES LABELS "netfault;multihost" TIMEOUT 900
                     SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
