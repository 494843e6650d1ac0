// A fingerprint of the environment's arithmetic: K envs stepped for a number
// of steps under the built-in random policy, every observation, reward, rate
// and position hashed bit for bit (FNV-1a, 64 bits). Two builds of the
// kernel that compute the same bits give the same digest; a test pins it.
// Two partial digests split the same bytes: `state` (rewards, rates and
// positions: the dynamics) and `observations` (what the agents see), so a
// change of the observation layout shows that it leaves the dynamics alone.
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

struct RolloutDigests {
  uint64_t all = 0;           // every value, in stepping order
  uint64_t state = 0;         // rewards, rates, UAV and GU positions
  uint64_t observations = 0;  // every observation taken
};

Status RolloutDigest(const DigestOptions& o, RolloutDigests* digest);

}  // namespace gamatr::env

#endif  // GAMATR_ENV_DIGEST_H_
