// Rollout sources: where a learner's on-policy batches come from. The
// learner service implements one over DDS; InProcessSource steps the
// environment library in this process with the learner's own actors.
// Thread safety: not thread-safe.
#ifndef GAMATR_RL_SOURCE_H_
#define GAMATR_RL_SOURCE_H_

#include <memory>
#include <vector>

#include "common/status.h"
#include "env/env.h"
#include "rl/actor.h"
#include "rl/batch.h"

namespace gamatr::rl {

class RolloutSource {
 public:
  virtual ~RolloutSource() = default;
  // The batch of iteration `iteration`, collected with policy `version`:
  // whole episodes (episode number = iteration) in every env it drives.
  virtual Status Collect(int64_t iteration, int64_t version,
                         RolloutBatch* out) = 0;
};

// Steps K envs (env ids first_env_id ..) with the given actors (shared
// modules, so the learner's updates are seen). Every agent of a step acts
// in the pairing order; one actor call covers all envs where that agent is
// at that position.
class InProcessSource : public RolloutSource {
 public:
  static Status Create(const env::EnvParams& params, uint64_t seed,
                       int num_envs, uint32_t first_env_id,
                       std::vector<Actor> actors,
                       std::unique_ptr<InProcessSource>* out);
  Status Collect(int64_t iteration, int64_t version,
                 RolloutBatch* out) override;

 private:
  InProcessSource(std::unique_ptr<env::BatchEnv> env, std::vector<Actor> actors,
                  uint64_t seed);
  std::unique_ptr<env::BatchEnv> env_;
  std::vector<Actor> actors_;
  uint64_t seed_;
};

}  // namespace gamatr::rl

#endif  // GAMATR_RL_SOURCE_H_
