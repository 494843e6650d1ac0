#include "runtime/inbox.h"

#include <algorithm>

namespace gamatr::runtime {

BroadcastInbox::Start* BroadcastInbox::FindStart(uint64_t id) {
  for (Start& s : starts_)
    if (s.id == id) return &s;
  return nullptr;
}

const BroadcastInbox::Start* BroadcastInbox::FindStart(uint64_t id) const {
  for (const Start& s : starts_)
    if (s.id == id) return &s;
  return nullptr;
}

void BroadcastInbox::Release(Entry* e) {
  if (e->msg) {
    e->msg->Clear();  // keeps the envs' messages for the next parse
    pool_.push_back(std::move(e->msg));
  }
  e->index.clear();
  index_pool_.push_back(std::move(e->index));
}

void BroadcastInbox::EraseAt(size_t i) {
  for (Entry& e : starts_[i].entries) Release(&e);
  starts_.erase(starts_.begin() + static_cast<std::ptrdiff_t>(i));
}

void BroadcastInbox::Unindex(Start& s, int step, int agent, uint32_t env_id) {
  for (Entry& e : s.entries) {
    if (e.step != step || e.agent != agent) continue;
    auto it = std::lower_bound(e.index.begin(), e.index.end(),
                               std::make_pair(env_id, -1));
    if (it != e.index.end() && it->first == env_id) e.index.erase(it);
  }
}

void BroadcastInbox::Add(msg::PairingBroadcast* b) {
  const uint64_t id = b->start_id();
  Start* s = FindStart(id);
  if (!s) {
    starts_.push_back(Start{id, {}});
    s = &starts_.back();
    // Evict the oldest starts other than the current one.
    size_t others = 0;
    for (const Start& t : starts_) others += t.id != current_;
    for (size_t i = 0; others > keep_ && i < starts_.size();) {
      if (starts_[i].id == current_) {
        ++i;
        continue;
      }
      EraseAt(i);
      --others;
    }
    s = FindStart(id);
    if (!s) return;  // keep_starts 0: an unknown start is not kept
  }
  const int step = static_cast<int>(b->step());
  const int agent = static_cast<int>(b->agent());
  // A later copy of an env replaces the earlier one.
  for (const auto& e : b->envs()) Unindex(*s, step, agent, e.env_id());
  Entry entry;
  entry.step = step;
  entry.agent = agent;
  if (pool_.empty()) {
    entry.msg = std::make_unique<msg::PairingBroadcast>();
  } else {
    entry.msg = std::move(pool_.back());
    pool_.pop_back();
  }
  entry.msg->Swap(b);
  if (!index_pool_.empty()) {
    entry.index = std::move(index_pool_.back());
    index_pool_.pop_back();
  }
  const auto& envs = entry.msg->envs();
  for (int i = 0; i < envs.size(); ++i)
    entry.index.emplace_back(envs[i].env_id(), i);
  // Sorted by env id; of two copies in one broadcast the later one wins.
  std::stable_sort(
      entry.index.begin(), entry.index.end(),
      [](const auto& x, const auto& y) { return x.first < y.first; });
  size_t w = 0;
  for (size_t r = 0; r < entry.index.size(); ++r) {
    if (w > 0 && entry.index[w - 1].first == entry.index[r].first) {
      entry.index[w - 1] = entry.index[r];
    } else {
      entry.index[w++] = entry.index[r];
    }
  }
  entry.index.resize(w);
  s->entries.push_back(std::move(entry));
}

const msg::EnvPairing* BroadcastInbox::Find(int step, int agent,
                                            uint32_t env_id) const {
  const Start* s = FindStart(current_);
  if (!s) return nullptr;
  for (const Entry& e : s->entries) {
    if (e.step != step || e.agent != agent) continue;
    auto it = std::lower_bound(e.index.begin(), e.index.end(),
                               std::make_pair(env_id, -1));
    if (it != e.index.end() && it->first == env_id)
      return &e.msg->envs(it->second);
  }
  return nullptr;
}

void BroadcastInbox::Drop(int step, int agent, uint32_t env_id) {
  Start* s = FindStart(current_);
  if (s) Unindex(*s, step, agent, env_id);
}

void BroadcastInbox::DropBefore(int step) {
  Start* s = FindStart(current_);
  if (!s) return;
  auto& es = s->entries;
  size_t w = 0;
  for (size_t r = 0; r < es.size(); ++r) {
    if (es[r].step < step) {
      Release(&es[r]);
    } else {
      if (w != r) es[w] = std::move(es[r]);
      ++w;
    }
  }
  es.resize(w);
}

void BroadcastInbox::EraseStart(uint64_t start_id) {
  for (size_t i = 0; i < starts_.size(); ++i) {
    if (starts_[i].id == start_id) {
      EraseAt(i);
      return;
    }
  }
}

std::vector<uint64_t> BroadcastInbox::Starts() const {
  std::vector<uint64_t> ids;
  for (const Start& s : starts_) ids.push_back(s.id);
  return ids;
}

}  // namespace gamatr::runtime
