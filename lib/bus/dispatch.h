// Dispatcher: one handler per topic for what a Transport receives. Each
// handler takes its topic's schema type, checked against the topic table
// when it is registered, so no caller compares topic names or casts
// messages.
//
//   bus::Dispatcher d;
//   d.On<msg::Hello>(kHelloTopic, [&](const std::string& key, msg::Hello* h) {
//     ...  // h == nullptr: the instance `key` went away
//     return Status::Ok();
//   });
//   GAMATR_RETURN_IF_ERROR(d.Subscribe(transport));
//   ... transport->Receive(&in, timeout); d.Dispatch(&in);
//
// Thread safety: not thread-safe; register, subscribe and dispatch from the
// thread that receives.
#ifndef GAMATR_BUS_DISPATCH_H_
#define GAMATR_BUS_DISPATCH_H_

#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "bus/topics.h"
#include "bus/transport.h"
#include "common/status.h"

namespace gamatr::bus {

class Dispatcher {
 public:
  // `m` is the message (the handler may move from it), or nullptr when the
  // instance `key` went away (disposed, or its writer is gone).
  template <typename T>
  using Handler = std::function<Status(const std::string& key, T* m)>;

  // The handler of `topic`, replacing any earlier one. A topic that is not
  // in the topic table or does not carry T makes Subscribe fail, naming it.
  template <typename T>
  Dispatcher& On(const std::string& topic, Handler<T> handler) {
    if (!status_.ok()) return *this;
    status_ = CheckSchema(topic, T::descriptor()->full_name());
    if (!status_.ok()) return *this;
    handlers_[topic] = [h = std::move(handler)](Incoming& in) {
      return h(in.key, in.valid ? static_cast<T*>(in.msg.get()) : nullptr);
    };
    return *this;
  }

  // Subscribes `t` to every topic with a handler.
  Status Subscribe(Transport* t) const;

  // Calls the handler of each message's topic, in order, and stops at the
  // first error. Messages of topics without a handler are skipped.
  Status Dispatch(std::vector<Incoming>* in) const;
  Status Dispatch(Incoming& in) const;

 private:
  static Status CheckSchema(const std::string& topic,
                            const std::string& schema);

  Status status_;
  std::map<std::string, std::function<Status(Incoming&)>> handlers_;
};

}  // namespace gamatr::bus

#endif  // GAMATR_BUS_DISPATCH_H_
