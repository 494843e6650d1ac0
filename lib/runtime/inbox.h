// BroadcastInbox: the pairing broadcasts a sim has received from its peers,
// by start id, then (step, agent), then env id. Peers may begin a start
// before this sim has seen its START, so broadcasts of unknown starts are
// kept too, the newest `keep_starts` start ids of them; the current start's
// are never evicted.
//
// The broadcasts are kept whole, as received: Add swaps a broadcast's
// contents into a message of the inbox's own pool, and a dropped one goes
// back to the pool cleared, so its storage (the envs' messages and their
// GU lists) is reused by the next. After the first few steps, buffering
// and dropping broadcasts of the same shape allocate nothing.
// Thread safety: not thread-safe.
#ifndef GAMATR_RUNTIME_INBOX_H_
#define GAMATR_RUNTIME_INBOX_H_

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "gamatr.pb.h"

namespace gamatr::runtime {

class BroadcastInbox {
 public:
  explicit BroadcastInbox(size_t keep_starts = 4) : keep_(keep_starts) {}

  // Buffers every env of `b` (a later copy of the same env replaces it).
  // `b` is left holding storage of the pool's (cleared), which the caller
  // may reuse: the bus parses the next sample into it (Transport::Recycle).
  void Add(msg::PairingBroadcast* b);
  // The start in progress (0: none); its broadcasts are never evicted.
  void SetCurrent(uint64_t start_id) { current_ = start_id; }
  // The broadcast of (step, agent) of the current start for env `env_id`,
  // or null. Valid until that broadcast is dropped or evicted.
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
  // One received broadcast: the message and, sorted by env id, the
  // positions of the envs it still serves in msg->envs().
  struct Entry {
    int step = 0;
    int agent = 0;
    std::unique_ptr<msg::PairingBroadcast> msg;
    std::vector<std::pair<uint32_t, int>> index;
  };
  struct Start {
    uint64_t id = 0;
    std::vector<Entry> entries;  // in arrival order
  };
  Start* FindStart(uint64_t id);
  const Start* FindStart(uint64_t id) const;
  // Removes env_id from the index of the entry of (step, agent) holding it.
  static void Unindex(Start& s, int step, int agent, uint32_t env_id);
  void Release(Entry* e);  // its message back to the pool
  void EraseAt(size_t i);  // starts_[i], its messages to the pool

  size_t keep_;
  uint64_t current_ = 0;
  std::vector<Start> starts_;  // arrival order of the start ids buffered
  std::vector<std::unique_ptr<msg::PairingBroadcast>> pool_;
  std::vector<std::vector<std::pair<uint32_t, int>>> index_pool_;
};

}  // namespace gamatr::runtime

#endif  // GAMATR_RUNTIME_INBOX_H_
