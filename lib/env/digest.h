// A fingerprint of the environment's arithmetic: K envs stepped for a number
// of steps under the built-in random policy, every observation, reward, rate
// and position hashed bit for bit (FNV-1a, 64 bits). Two builds of the
// kernel that compute the same bits give the same digest; a test pins it.
// Thread safety: pure function.
#ifndef GAMATR_ENV_DIGEST_H_
#define GAMATR_ENV_DIGEST_H_

#include <cstdint>

#include "common/status.h"
#include "env/params.h"

namespace gamatr::env {

struct DigestOptions {
  EnvParams params;
  uint64_t seed = 1;
  int num_envs = 4;  // K
  int steps = 250;   // per env; episodes reset when done
};

Status RolloutDigest(const DigestOptions& o, uint64_t* digest);

}  // namespace gamatr::env

#endif  // GAMATR_ENV_DIGEST_H_
