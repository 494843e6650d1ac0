#include "runtime/inbox.h"

#include <algorithm>

namespace gamatr::runtime {

void BroadcastInbox::Add(const msg::PairingBroadcast& b) {
  const uint64_t id = b.start_id();
  if (!by_start_.count(id)) {
    order_.push_back(id);
    // Evict the oldest starts other than the current one.
    size_t others = 0;
    for (uint64_t s : order_) others += s != current_;
    for (auto it = order_.begin(); others > keep_ && it != order_.end();) {
      if (*it == current_) {
        ++it;
        continue;
      }
      by_start_.erase(*it);
      it = order_.erase(it);
      --others;
    }
  }
  auto& slot =
      by_start_[id][{static_cast<int>(b.step()), static_cast<int>(b.agent())}];
  for (const auto& e : b.envs()) slot[e.env_id()] = e;
}

const msg::EnvPairing* BroadcastInbox::Find(int step, int agent,
                                            uint32_t env_id) const {
  auto s = by_start_.find(current_);
  if (s == by_start_.end()) return nullptr;
  auto it = s->second.find({step, agent});
  if (it == s->second.end()) return nullptr;
  auto e = it->second.find(env_id);
  return e == it->second.end() ? nullptr : &e->second;
}

void BroadcastInbox::Drop(int step, int agent, uint32_t env_id) {
  auto s = by_start_.find(current_);
  if (s == by_start_.end()) return;
  auto it = s->second.find({step, agent});
  if (it != s->second.end()) it->second.erase(env_id);
}

void BroadcastInbox::DropBefore(int step) {
  auto s = by_start_.find(current_);
  if (s == by_start_.end()) return;
  s->second.erase(s->second.begin(), s->second.lower_bound({step, 0}));
}

void BroadcastInbox::EraseStart(uint64_t start_id) {
  by_start_.erase(start_id);
  order_.erase(std::remove(order_.begin(), order_.end(), start_id),
               order_.end());
}

std::vector<uint64_t> BroadcastInbox::Starts() const {
  return std::vector<uint64_t>(order_.begin(), order_.end());
}

}  // namespace gamatr::runtime
