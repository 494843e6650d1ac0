// Transport: the seam between the runtime logic (sim, learner, monitor)
// and the bus. Messages are protobufs published on named gamatr topics with
// a key; Receive waits on every subscribed topic at once and returns parsed
// messages (samples that fail to parse or check are dropped and counted per
// topic). DdsTransport runs over Cyclone DDS; LocalHub / LocalTransport
// connect transports inside one process for tests.
// Thread safety: one thread per Transport; LocalHub is thread-safe.
#ifndef GAMATR_BUS_TRANSPORT_H_
#define GAMATR_BUS_TRANSPORT_H_

#include <google/protobuf/message.h>

#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "bus/bus.h"
#include "common/status.h"

namespace gamatr::bus {

struct Incoming {
  std::string topic;
  std::string key;
  bool valid = true;  // false: an instance went away (key set, no message)
  InstanceState state = InstanceState::kAlive;
  std::unique_ptr<google::protobuf::Message> msg;  // set when valid
};

class Transport {
 public:
  virtual ~Transport() = default;
  virtual Status Subscribe(const std::string& topic) = 0;
  // From its Subscribe on, `topic`'s samples that this transport publishes
  // itself are not delivered back to it (over DDS: its reader ignores the
  // participant's own writers, so they do not match). Call before
  // Subscribe; FailedPrecondition after.
  virtual Status IgnoreOwn(const std::string& topic) = 0;
  // Creates the writer of a topic now, so readers match before the first
  // publish (samples of volatile topics reach only matched readers).
  virtual Status Advertise(const std::string& topic) = 0;
  virtual Status Publish(const std::string& topic, const std::string& key,
                         const google::protobuf::Message& m,
                         double timeout_s = 30.0) = 0;
  // Waits up to timeout_s until any subscribed topic has data; appends all.
  virtual Status Receive(std::vector<Incoming>* out, double timeout_s) = 0;
  // Rejected samples per topic so far.
  virtual std::map<std::string, RejectCounts> Rejected() const = 0;
  // Readers matched on a published topic (0 if unknown).
  virtual int Matched(const std::string& topic) const = 0;
  // How many of `names` have a reader matched on the advertised `topic`
  // (BusOptions::endpoint_name; a reader without one is not counted).
  virtual int MatchedOf(const std::string& topic,
                        const std::vector<std::string>& names) const = 0;
  // Waits until at least one reader of the advertised `topic` has matched
  // and every matched reader has acknowledged all samples published so far;
  // Timeout status after timeout_s. Called before exiting so that nothing
  // published is lost with the writer. A reader that matched after a sample
  // was written is not waited for on it (DDS counts its acknowledgements
  // from the match on): the latched history a late joiner is served needs
  // an end-to-end receipt (the monitor's Hello, for metrics).
  virtual Status Drain(const std::string& topic, double timeout_s) = 0;
  // Advertises `topic` and waits up to timeout_s until at least `n` readers
  // whose endpoint name begins with `name_prefix` have matched its writer
  // (bus::kRecorderEndpointPrefix: recorders); Timeout status, with the
  // count reached ("weights: 0 of 1 'recorder/' readers matched"), if they
  // do not.
  virtual Status WaitForReaders(const std::string& topic,
                                const std::string& name_prefix, int n,
                                double timeout_s) = 0;
  // Hands back received messages once their handlers are done with them,
  // and clears `in`: a transport may parse later samples of the same topic
  // into them, reusing their storage (a message a handler moved from or
  // swapped with is as good). Optional: the default only clears.
  virtual void Recycle(std::vector<Incoming>* in) { in->clear(); }
};

// A new, empty message of the schema carried on `topic` (nullptr if none).
std::unique_ptr<google::protobuf::Message> NewMessageFor(
    const std::string& topic);

class DdsTransport : public Transport {
 public:
  static Status Open(const BusOptions& options,
                     std::unique_ptr<DdsTransport>* out);
  Status Subscribe(const std::string& topic) override;
  Status IgnoreOwn(const std::string& topic) override;
  Status Advertise(const std::string& topic) override;
  Status Publish(const std::string& topic, const std::string& key,
                 const google::protobuf::Message& m, double timeout_s) override;
  Status Receive(std::vector<Incoming>* out, double timeout_s) override;
  // Keeps up to kSparePerTopic messages per topic; Receive parses into them.
  void Recycle(std::vector<Incoming>* in) override;
  std::map<std::string, RejectCounts> Rejected() const override {
    return rejected_;
  }
  int Matched(const std::string& topic) const override;
  int MatchedOf(const std::string& topic,
                const std::vector<std::string>& names) const override;
  Status Drain(const std::string& topic, double timeout_s) override;
  Status WaitForReaders(const std::string& topic,
                        const std::string& name_prefix, int n,
                        double timeout_s) override;
  // Waits (on the writer's WaitSet) until `n` readers of an advertised
  // topic match; false on timeout or if the topic is not advertised.
  bool WaitMatched(const std::string& topic, int n, double timeout_s) const;
  Participant& participant() { return participant_; }

 private:
  Participant participant_;
  Entity waitset_;
  std::map<std::string, std::unique_ptr<RawWriter>> writers_;
  std::map<std::string, std::unique_ptr<RawReader>> readers_;
  std::map<std::string, RejectCounts> rejected_;
  // Messages handed back by Recycle, per topic, for Receive to parse into.
  static constexpr size_t kSparePerTopic = 8;
  std::map<std::string, std::vector<std::unique_ptr<google::protobuf::Message>>>
      spare_;
  std::set<std::string> ignore_own_;
  std::string buffer_;
};

// In-process fan-out of published messages to every LocalTransport that
// subscribed to the topic. Latched topics (weights, control, metrics, hello)
// keep the last message per key for late subscribers, like the DDS QoS.
class LocalHub {
 public:
  struct Item {
    std::string topic, key, bytes;
    bool valid = true;
    int from = -1;  // the publisher's subscriber id, if it has one
  };
  void Publish(const Item& item);
  // Registers a subscriber queue; returns its id.
  int Attach();
  void Subscribe(int id, const std::string& topic);
  // Items `id` itself publishes on `topic` skip its queue.
  void IgnoreOwn(int id, const std::string& topic);
  // Blocks until the queue of `id` is non-empty or the timeout passes.
  std::vector<Item> Drain(int id, double timeout_s);
  // Delivers an instance-gone notification for `key` on `topic`.
  void Gone(const std::string& topic, const std::string& key);
  // Drops the kept message of `key` on `topic` without a notification, as
  // for a writer whose process died: later subscribers do not hear it, and
  // the current ones only notice its silence.
  void Unlatch(const std::string& topic, const std::string& key);

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<std::deque<Item>> queues_;
  std::vector<std::vector<std::string>> subs_;
  std::vector<std::set<std::string>> ignore_own_;
  std::map<std::string, std::map<std::string, std::string>> latched_;
};

class LocalTransport : public Transport {
 public:
  explicit LocalTransport(LocalHub* hub) : hub_(hub), id_(hub->Attach()) {}
  Status Subscribe(const std::string& topic) override;
  Status IgnoreOwn(const std::string& topic) override;
  Status Advertise(const std::string&) override { return Status::Ok(); }
  Status Publish(const std::string& topic, const std::string& key,
                 const google::protobuf::Message& m, double timeout_s) override;
  Status Receive(std::vector<Incoming>* out, double timeout_s) override;
  std::map<std::string, RejectCounts> Rejected() const override {
    return rejected_;
  }
  int Matched(const std::string&) const override { return 1 << 20; }
  // The hub delivers to every subscriber as it publishes: all match.
  int MatchedOf(const std::string&,
                const std::vector<std::string>& names) const override {
    return static_cast<int>(names.size());
  }
  // Delivery into the hub's queues is synchronous: nothing to wait for.
  Status Drain(const std::string&, double) override { return Status::Ok(); }
  // Every subscriber of the hub is matched from its Subscribe on.
  Status WaitForReaders(const std::string&, const std::string&, int,
                        double) override {
    return Status::Ok();
  }

 private:
  LocalHub* hub_;
  int id_;
  std::map<std::string, RejectCounts> rejected_;
  std::set<std::string> subscribed_;
};

}  // namespace gamatr::bus

#endif  // GAMATR_BUS_TRANSPORT_H_
