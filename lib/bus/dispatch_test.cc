#include "bus/dispatch.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "bus/topics.h"
#include "gamatr.pb.h"

namespace gamatr::bus {
namespace {

TEST(DispatchTest, EachTopicReachesItsTypedHandlerInOrder) {
  LocalHub hub;
  LocalTransport rx(&hub), tx(&hub);
  std::vector<std::string> seen;
  Dispatcher d;
  d.On<msg::Hello>(kHelloTopic, [&](const std::string& key, msg::Hello* h) {
     seen.push_back(h ? "hello " + h->role() : "gone " + key);
     return Status::Ok();
   }).On<msg::Metric>(kMetricsTopic, [&](const std::string&, msg::Metric* m) {
    seen.push_back("metric " + m->name());
    return Status::Ok();
  });
  ASSERT_TRUE(d.Subscribe(&rx).ok());
  msg::Hello h;
  h.set_role("sim");
  h.set_instance("a");
  msg::Metric m;
  m.set_name("x");
  msg::Probe p;  // a topic without a handler is not even subscribed
  ASSERT_TRUE(tx.Publish(kHelloTopic, "a", h, 1).ok());
  ASSERT_TRUE(tx.Publish(kMetricsTopic, "k", m, 1).ok());
  ASSERT_TRUE(tx.Publish(kPingTopic, "p", p, 1).ok());
  hub.Gone(kHelloTopic, "a");
  std::vector<Incoming> in;
  ASSERT_TRUE(rx.Receive(&in, 1).ok());
  ASSERT_TRUE(d.Dispatch(&in).ok());
  EXPECT_EQ(seen,
            (std::vector<std::string>{"hello sim", "metric x", "gone a"}));
}

TEST(DispatchTest, AHandlersErrorStopsTheBatch) {
  Dispatcher d;
  int calls = 0;
  d.On<msg::Metric>(kMetricsTopic, [&](const std::string&, msg::Metric*) {
    ++calls;
    return Status::Internal("full");
  });
  std::vector<Incoming> in(2);
  for (auto& i : in) {
    i.topic = kMetricsTopic;
    i.msg = std::make_unique<msg::Metric>();
  }
  Status s = d.Dispatch(&in);
  EXPECT_EQ(s.message(), "full");
  EXPECT_EQ(calls, 1);
}

TEST(DispatchTest, AHandlerOfTheWrongTypeOrTopicIsAnErrorNamingIt) {
  LocalHub hub;
  LocalTransport t(&hub);
  Dispatcher wrong;
  wrong.On<msg::Metric>(kHelloTopic, [](const std::string&, msg::Metric*) {
    return Status::Ok();
  });
  Status s = wrong.Subscribe(&t);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("'hello' carries gamatr.msg.Hello"),
            std::string::npos)
      << s.message();
  Dispatcher unknown;
  unknown.On<msg::Hello>("no_such_topic", [](const std::string&, msg::Hello*) {
    return Status::Ok();
  });
  s = unknown.Subscribe(&t);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("no_such_topic"), std::string::npos);
}

}  // namespace
}  // namespace gamatr::bus
