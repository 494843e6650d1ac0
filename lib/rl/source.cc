#include "rl/source.h"

namespace gamatr::rl {

Status InProcessSource::Create(const Options& o, std::vector<Actor> actors,
                               std::unique_ptr<InProcessSource>* out) {
  if (static_cast<int>(actors.size()) != o.params.M) {
    return Status::InvalidArgument("actors: need one per agent");
  }
  std::unique_ptr<NetRollout> rollout;
  GAMATR_RETURN_IF_ERROR(NetRollout::Create(o, &rollout));
  out->reset(new InProcessSource(std::move(rollout), std::move(actors)));
  return Status::Ok();
}

InProcessSource::InProcessSource(std::unique_ptr<NetRollout> rollout,
                                 std::vector<Actor> actors)
    : rollout_(std::move(rollout)), actors_(std::move(actors)) {}

Status InProcessSource::Collect(int64_t iteration, int64_t version,
                                RolloutBatch* b) {
  const auto& builtin = rollout_->options().builtin;
  nets_.resize(actors_.size());
  for (size_t a = 0; a < actors_.size(); ++a) {
    if (builtin.empty() || !builtin[a])
      GAMATR_RETURN_IF_ERROR(CopyToPolicyNet(actors_[a], &nets_[a]));
  }
  return rollout_->Collect(iteration, version, nets_, b);
}

}  // namespace gamatr::rl
