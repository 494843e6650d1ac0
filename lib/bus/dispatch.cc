#include "bus/dispatch.h"

namespace gamatr::bus {

Status Dispatcher::CheckSchema(const std::string& topic,
                               const std::string& schema) {
  const TopicInfo* info = FindTopic(topic);
  if (info == nullptr)
    return Status::InvalidArgument("dispatch: unknown topic '" + topic + "'");
  if (info->schema() != schema) {
    return Status::InvalidArgument("dispatch: topic '" + topic + "' carries " +
                                   info->schema() + ", not " + schema);
  }
  return Status::Ok();
}

Status Dispatcher::Subscribe(Transport* t) const {
  GAMATR_RETURN_IF_ERROR(status_);
  for (const auto& [topic, handler] : handlers_)
    GAMATR_RETURN_IF_ERROR(t->Subscribe(topic));
  return Status::Ok();
}

Status Dispatcher::Dispatch(Incoming& in) const {
  GAMATR_RETURN_IF_ERROR(status_);
  auto it = handlers_.find(in.topic);
  if (it == handlers_.end()) return Status::Ok();
  if (in.valid && in.msg == nullptr)
    return Status::Internal("dispatch: " + in.topic + ": no message");
  return it->second(in);
}

Status Dispatcher::Dispatch(std::vector<Incoming>* in) const {
  for (Incoming& m : *in) GAMATR_RETURN_IF_ERROR(Dispatch(m));
  return Status::Ok();
}

}  // namespace gamatr::bus
