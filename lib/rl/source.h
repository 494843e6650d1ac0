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
#include "env/policies.h"
#include "rl/actor.h"
#include "rl/batch.h"
#include "rl/net_rollout.h"
#include "rl/policy.h"

namespace gamatr::rl {

class RolloutSource {
 public:
  virtual ~RolloutSource() = default;
  // The batch of iteration `iteration`, collected with policy `version`:
  // the window WindowOf(iteration, ...) in every env it drives.
  virtual Status Collect(int64_t iteration, int64_t version,
                         RolloutBatch* out) = 0;
};

// Steps K envs (env ids first_env_id ..) with the given actors (shared
// modules, so the learner's updates are seen): a NetRollout whose nets are
// the actors' acting copies, refreshed at every Collect (rl/net_rollout.h:
// the turn structure, built-in opponents, windows).
class InProcessSource : public RolloutSource {
 public:
  using Options = NetRollout::Options;
  static Status Create(const Options& options, std::vector<Actor> actors,
                       std::unique_ptr<InProcessSource>* out);
  Status Collect(int64_t iteration, int64_t version,
                 RolloutBatch* out) override;
  const NetRollout& rollout() const { return *rollout_; }

 private:
  InProcessSource(std::unique_ptr<NetRollout> rollout,
                  std::vector<Actor> actors);

  std::unique_ptr<NetRollout> rollout_;
  std::vector<Actor> actors_;
  std::vector<PolicyNet> nets_;  // acting copies, refreshed per Collect
};

}  // namespace gamatr::rl

#endif  // GAMATR_RL_SOURCE_H_
