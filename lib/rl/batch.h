// RolloutBatch: the on-policy data of one iteration from one or more rollout
// workers, in plain arrays so any source (in-process, DDS) can fill it.
//
// A batch holds T consecutive steps of E envs for M agents (row-major
// [t][e][m][...]): whole episodes, or a window of T_max / T consecutive
// windows of each env's episode (train.rollout_steps). obs has T + 1 steps,
// the last being each env's observation after the window, used to bootstrap
// the value at the cut (the time limit, or the end of the window).
// Thread safety: plain value type.
#ifndef GAMATR_RL_BATCH_H_
#define GAMATR_RL_BATCH_H_

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"

namespace gamatr::rl {

struct RolloutBatch {
  int T = 0, E = 0, M = 0, N = 0, D = 0;
  int64_t policy_version = 0;
  int episode_length = 0;         // T_max of the envs; 0: T (whole episodes)
  std::vector<float> obs;         // (T+1) E M D
  std::vector<float> vel;         // T E M 3, unclipped Gaussian samples
  std::vector<uint8_t> pairing;   // T E M N
  std::vector<uint8_t> allowed;   // T E M N, the pairing mask
  std::vector<int16_t> count_lo;  // T E M
  std::vector<int16_t> count_hi;  // T E M
  std::vector<int8_t> power;      // T E M, option - 1 (0..3)
  std::vector<int8_t> bandwidth;  // T E M, option - 1
  std::vector<float> logp;        // T E M, behaviour log-probability
  std::vector<float> reward;      // T E M
  std::vector<float> mean_rate;   // T E M, Mbit/s, over the agent's GUs
  std::vector<float> std_rate;    // T E M, Mbit/s, population std of those

  // Allocates every array for the given shape (zero-filled).
  void Resize(int T, int E, int M, int N, int D);
  // Checks array sizes and value ranges; names the first bad field.
  Status Validate() const;
  // Appends the episodes of `other` (same T, M, N, D) as more envs.
  Status Append(const RolloutBatch& other);

  size_t StepIndex(int t, int e, int m) const {
    return (static_cast<size_t>(t) * E + e) * M + m;
  }
  // Sum of rewards per agent, averaged over the E episodes; for a window
  // shorter than the episode, the mean reward per step times the episode
  // length (the episode reward at the window's rate).
  std::vector<double> MeanEpisodeReward() const;
  // GUs paired per step per agent, averaged over all T x E steps.
  std::vector<double> MeanPairedGus() const;
};

// params.reward = system: replaces every reward of a step by the system
// reward of that step (env::SystemReward over the agents' mean_rate,
// std_rate and paired counts, in double, rounded to float). Every source
// calls it on the batch it delivers, so the in-process and the distributed
// batches agree bit for bit.
void ApplySystemReward(double lambda, RolloutBatch* b);

// The order in which update `update`'s epoch `epoch` visits `units`
// samples (rows, or env columns) when it splits them into minibatches: a
// permutation of 0 .. units - 1 drawn from (seed, update, epoch) alone, so a
// resumed run shuffles as an uninterrupted one.
std::vector<int64_t> MinibatchOrder(uint64_t seed, int64_t update, int epoch,
                                    int64_t units);

// Writes the shape (5 int32: T, E, M, N, D), the observations and the
// rewards of a batch as raw little-endian arrays, for bit-exact comparisons.
// Creates the parent directory if needed.
Status WriteBatchDump(const RolloutBatch& b, const std::string& path);
// DIR/batch-<iteration>.bin, the name both trainers use for --dump-batches.
std::string BatchDumpPath(const std::string& dir, int64_t iteration);

}  // namespace gamatr::rl

#endif  // GAMATR_RL_BATCH_H_
