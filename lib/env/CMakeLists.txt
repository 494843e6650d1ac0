# The environment model: pure C++ (no I/O, no DDS, no torch; JSON only for
# the eval case decoder).
add_library(gamatr_env rng.cc params.cc channel.cc pairing.cc env.cc policies.cc digest.cc
            eval_case.cc fast_math.cc)
target_link_libraries(gamatr_env PUBLIC gamatr_common PRIVATE nlohmann_json::nlohmann_json
                      Eigen3::Eigen)
# Position-independent: the Python extension (python/) links it.
# -fno-semantic-interposition keeps calls inside the library inlinable
# (nothing interposes its symbols), as without -fPIC.
set_target_properties(gamatr_env PROPERTIES POSITION_INDEPENDENT_CODE ON)
# -ffp-contract=off: no fused multiply-add, so every build and clone
# (env/simd.h) rounds the same way.
target_compile_options(gamatr_env PRIVATE -O3 -fno-math-errno -ffp-contract=off
                       -fno-semantic-interposition)
# No trapping math for the elementwise kernels: lets the compiler turn their
# comparisons into selects and widen the loops. It changes no result (no
# code here reads the floating-point exception flags).
set_source_files_properties(fast_math.cc PROPERTIES COMPILE_OPTIONS
                            -fno-trapping-math)

gamatr_test(env_test
  SOURCES params_test.cc channel_test.cc pairing_test.cc env_test.cc
          policies_test.cc rng_test.cc fast_math_test.cc
  LIBS gamatr_env Eigen3::Eigen)
gamatr_fuzz(eval_fuzz SOURCES eval_fuzz.cc LIBS gamatr_env)
