# gamatr_test(NAME SOURCES... LIBS libs... [LABELS l...] [PCH_FROM target]
#             [DEFINES d...]): a GoogleTest binary whose cases are discovered
# when ctest runs (so building does not run the binary). PCH_FROM reuses a
# library's precompiled header; DEFINES are private compile definitions.
# With GAMATR_BUILD_TESTS=OFF it does nothing.
function(gamatr_test name)
  cmake_parse_arguments(T "" "PCH_FROM" "SOURCES;LIBS;LABELS;DEFINES" ${ARGN})
  if(NOT GAMATR_BUILD_TESTS)
    return()
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                        ${CMAKE_BINARY_DIR}/tests)
  if(T_PCH_FROM)
    target_precompile_headers(${name} REUSE_FROM ${T_PCH_FROM})
  endif()
  if(T_DEFINES)
    target_compile_definitions(${name} PRIVATE ${T_DEFINES})
  endif()
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
                       PROPERTIES LABELS "${T_LABELS}")
endfunction()

# A fuzz target: FUZZ.cc defines LLVMFuzzerTestOneInput. With GAMATR_FUZZ
# (clang) it is a libFuzzer binary, -fsanitize=fuzzer,address,undefined;
# otherwise it links lib/common/fuzz_main.cc, which runs every file of its
# committed corpus (tests/fuzz/<name>/) once, and ctest runs that as the
# regression test of every finding.
function(gamatr_fuzz name)
  cmake_parse_arguments(F "" "PCH_FROM" "SOURCES;LIBS" ${ARGN})
  if(NOT GAMATR_BUILD_TESTS AND NOT GAMATR_FUZZ)
    return()
  endif()
  add_executable(${name} ${F_SOURCES})
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                        ${CMAKE_BINARY_DIR}/fuzz)
  if(F_PCH_FROM)
    target_precompile_headers(${name} REUSE_FROM ${F_PCH_FROM})
  endif()
  if(GAMATR_FUZZ)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(${name} PRIVATE ${PROJECT_SOURCE_DIR}/lib/common/fuzz_main.cc)
  endif()
  add_dependencies(gamatr_fuzz_all ${name})
  # A libFuzzer binary given -runs=0 runs its corpus once and exits.
  if(GAMATR_FUZZ)
    set(once -runs=0)
  endif()
  add_test(NAME fuzz_corpus_${name}
           COMMAND ${name} ${once} ${PROJECT_SOURCE_DIR}/tests/fuzz/${name})
  set_tests_properties(fuzz_corpus_${name} PROPERTIES LABELS "fuzz" TIMEOUT 120)
endfunction()
