// BroadcastInbox: the pairing broadcasts a sim has received from its peers,
// by start id, then (step, agent), then env id. Peers may begin a start
// before this sim has seen its START, so broadcasts of unknown starts are
// kept too, the newest `keep_starts` start ids of them; the current start's
// are never evicted.
// Thread safety: not thread-safe.
#ifndef GAMATR_RUNTIME_INBOX_H_
#define GAMATR_RUNTIME_INBOX_H_

#include <cstdint>
#include <deque>
#include <map>
#include <utility>
#include <vector>

#include "gamatr.pb.h"

namespace gamatr::runtime {

class BroadcastInbox {
 public:
  explicit BroadcastInbox(size_t keep_starts = 4) : keep_(keep_starts) {}

  // Buffers every env of `b` (a later copy of the same env replaces it).
  void Add(const msg::PairingBroadcast& b);
  // The start in progress (0: none); its broadcasts are never evicted.
  void SetCurrent(uint64_t start_id) { current_ = start_id; }
  // The broadcast of (step, agent) of the current start for env `env_id`,
  // or null.
  const msg::EnvPairing* Find(int step, int agent, uint32_t env_id) const;
  // Drops one env's broadcast of the current start (a bad one).
  void Drop(int step, int agent, uint32_t env_id);
  // Drops the current start's broadcasts of steps before `step`.
  void DropBefore(int step);
  // Drops every broadcast of a start.
  void EraseStart(uint64_t start_id);
  // Start ids with buffered broadcasts, oldest first.
  std::vector<uint64_t> Starts() const;

 private:
  using Steps =
      std::map<std::pair<int, int>, std::map<uint32_t, msg::EnvPairing>>;
  size_t keep_;
  uint64_t current_ = 0;
  std::map<uint64_t, Steps> by_start_;
  std::deque<uint64_t> order_;  // arrival order of the start ids buffered
};

}  // namespace gamatr::runtime

#endif  // GAMATR_RUNTIME_INBOX_H_
