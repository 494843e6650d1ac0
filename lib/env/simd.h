// GAMATR_ENV_CLONES: compiles a hot kernel function three times, for
// AVX-512F, AVX2 and the x86-64 baseline, and picks the clone once at load
// time from the CPU (GCC/Clang target_clones). The wider ISAs mean wider
// lanes only: floating-point contraction is off for lib/env, so no fused
// multiply-add is formed and every clone computes the same bits (the digest
// test pins them; env/fast_math_test compares against Eigen).
// Elsewhere (other architectures, sanitizer builds) it expands to nothing.
#ifndef GAMATR_ENV_SIMD_H_
#define GAMATR_ENV_SIMD_H_

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define GAMATR_ENV_SANITIZED 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define GAMATR_ENV_SANITIZED 1
#endif

#if defined(__x86_64__) && !defined(GAMATR_ENV_SANITIZED) && \
    !defined(GAMATR_NO_CLONES)
#define GAMATR_ENV_CLONES \
  __attribute__((target_clones("avx512f", "avx2", "default")))
// Set where GAMATR_ENV_CLONES clones: code with explicit AVX2 / AVX-512
// paths (env/rng.cc) builds them only then.
#define GAMATR_ENV_HAVE_CLONES 1
#else
#define GAMATR_ENV_CLONES
#endif

#endif  // GAMATR_ENV_SIMD_H_
