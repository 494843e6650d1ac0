#include "runtime/inbox.h"

#include <gtest/gtest.h>

namespace gamatr::runtime {
namespace {

msg::PairingBroadcast Broadcast(uint64_t start, int step, int agent,
                                std::vector<uint32_t> envs) {
  msg::PairingBroadcast b;
  b.set_start_id(start);
  b.set_step(step);
  b.set_agent(agent);
  for (uint32_t e : envs) {
    auto* p = b.add_envs();
    p->set_env_id(e);
    p->add_gus(e % 3);
  }
  return b;
}

TEST(BroadcastInboxTest, KeepsTheNewestUnknownStartsAndAlwaysTheCurrent) {
  BroadcastInbox in(3);
  in.SetCurrent(10);
  in.Add(Broadcast(10, 0, 1, {0}));
  for (uint64_t s = 1; s <= 6; ++s) in.Add(Broadcast(s, 0, 1, {0}));
  // The current start stays although it arrived first; of the six unknown
  // ones the newest three are kept.
  EXPECT_EQ(in.Starts(), (std::vector<uint64_t>{10, 4, 5, 6}));
  ASSERT_NE(in.Find(0, 1, 0), nullptr);
  // Once the window ends its start is erased; the next start's early
  // broadcasts are there when it becomes current.
  in.EraseStart(10);
  in.SetCurrent(6);
  EXPECT_EQ(in.Starts(), (std::vector<uint64_t>{4, 5, 6}));
  EXPECT_NE(in.Find(0, 1, 0), nullptr);
  in.SetCurrent(3);  // evicted
  EXPECT_EQ(in.Find(0, 1, 0), nullptr);
}

TEST(BroadcastInboxTest, FindsDropsAndForgetsPastSteps) {
  BroadcastInbox in;
  in.SetCurrent(7);
  in.Add(Broadcast(7, 0, 0, {100, 101}));
  in.Add(Broadcast(7, 1, 0, {100}));
  in.Add(Broadcast(8, 0, 0, {100}));  // another start
  ASSERT_NE(in.Find(0, 0, 101), nullptr);
  EXPECT_EQ(in.Find(0, 0, 101)->gus(0), 101u % 3);
  EXPECT_EQ(in.Find(0, 1, 100), nullptr);  // agent 1 sent nothing
  in.Drop(0, 0, 101);
  EXPECT_EQ(in.Find(0, 0, 101), nullptr);
  EXPECT_NE(in.Find(0, 0, 100), nullptr);
  in.DropBefore(1);
  EXPECT_EQ(in.Find(0, 0, 100), nullptr);
  EXPECT_NE(in.Find(1, 0, 100), nullptr);
  in.SetCurrent(8);  // the other start is untouched
  EXPECT_NE(in.Find(0, 0, 100), nullptr);
}

}  // namespace
}  // namespace gamatr::runtime
