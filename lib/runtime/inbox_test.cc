#include "runtime/inbox.h"

#include <gtest/gtest.h>

#include <set>

namespace gamatr::runtime {
namespace {

msg::PairingBroadcast Broadcast(uint64_t start, int step, int agent,
                                std::vector<uint32_t> envs, uint32_t gu = 0) {
  msg::PairingBroadcast b;
  b.set_start_id(start);
  b.set_step(step);
  b.set_agent(agent);
  for (uint32_t e : envs) {
    auto* p = b.add_envs();
    p->set_env_id(e);
    p->add_gus(gu ? gu : e % 3);
  }
  return b;
}

void Add(BroadcastInbox* in, msg::PairingBroadcast b) { in->Add(&b); }

TEST(BroadcastInboxTest, KeepsTheNewestUnknownStartsAndAlwaysTheCurrent) {
  BroadcastInbox in(3);
  in.SetCurrent(10);
  Add(&in, Broadcast(10, 0, 1, {0}));
  for (uint64_t s = 1; s <= 6; ++s) Add(&in, Broadcast(s, 0, 1, {0}));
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
  Add(&in, Broadcast(7, 0, 0, {100, 101}));
  Add(&in, Broadcast(7, 1, 0, {100}));
  Add(&in, Broadcast(8, 0, 0, {100}));  // another start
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

TEST(BroadcastInboxTest, KeepingNoUnknownStartsKeepsTheCurrentOneOnly) {
  BroadcastInbox in(0);
  in.SetCurrent(2);
  Add(&in, Broadcast(5, 0, 1, {0}));  // unknown: not kept
  Add(&in, Broadcast(2, 0, 1, {0}));
  EXPECT_EQ(in.Starts(), (std::vector<uint64_t>{2}));
  EXPECT_NE(in.Find(0, 1, 0), nullptr);
}

TEST(BroadcastInboxTest, ALaterCopyOfAnEnvReplacesTheEarlierOne) {
  BroadcastInbox in;
  in.SetCurrent(1);
  Add(&in, Broadcast(1, 0, 1, {5, 6}, 1));
  Add(&in, Broadcast(1, 0, 1, {6}, 2));
  ASSERT_NE(in.Find(0, 1, 5), nullptr);
  EXPECT_EQ(in.Find(0, 1, 5)->gus(0), 1u);
  ASSERT_NE(in.Find(0, 1, 6), nullptr);
  EXPECT_EQ(in.Find(0, 1, 6)->gus(0), 2u);
  // Dropping the newer copy leaves none (not the older one).
  in.Drop(0, 1, 6);
  EXPECT_EQ(in.Find(0, 1, 6), nullptr);
  // Within one broadcast the later copy of an env wins too.
  msg::PairingBroadcast b = Broadcast(1, 1, 1, {7}, 3);
  auto* again = b.add_envs();
  again->set_env_id(7);
  again->add_gus(4);
  in.Add(&b);
  ASSERT_NE(in.Find(1, 1, 7), nullptr);
  EXPECT_EQ(in.Find(1, 1, 7)->gus(0), 4u);
}

TEST(BroadcastInboxTest, DroppedBroadcastsLendTheirStorageToTheNextOnes) {
  // A sim's steps: receive a broadcast into a reused message, hand it to
  // the inbox, drop the step. The messages the inbox hands back and the
  // envs' messages inside them are the same few objects step after step.
  BroadcastInbox in;
  in.SetCurrent(3);
  msg::PairingBroadcast received;
  std::set<const void*> env_objects;
  for (int step = 0; step < 50; ++step) {
    received.Clear();  // what a parse into a reused message does first
    received.set_start_id(3);
    received.set_step(step);
    received.set_agent(1);
    for (uint32_t e = 0; e < 4; ++e) {
      auto* p = received.add_envs();
      p->set_env_id(e);
      p->add_gus(e);
    }
    in.Add(&received);
    EXPECT_EQ(received.envs_size(), 0);  // the inbox's cleared storage
    for (uint32_t e = 0; e < 4; ++e) {
      const msg::EnvPairing* p = in.Find(step, 1, e);
      ASSERT_NE(p, nullptr);
      EXPECT_EQ(p->gus(0), e);
      env_objects.insert(p);
    }
    in.DropBefore(step + 1);
    EXPECT_EQ(in.Find(step, 1, 0), nullptr);
  }
  // Two messages take turns (the one received into, the inbox's): 8 env
  // objects in all, not 4 per step.
  EXPECT_LE(env_objects.size(), 8u);
}

}  // namespace
}  // namespace gamatr::runtime
