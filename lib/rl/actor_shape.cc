#include "rl/actor_shape.h"

#include <memory>
#include <string>

#include "env/policies.h"

namespace gamatr::rl {

Status ActorNetOptions(const msg::ActorShape& shape,
                       const env::ObsLayout& layout, PolicyNetOptions* out) {
  if (shape.actor_hidden() < 1 || shape.actor_hidden() > 65536)
    return Status::InvalidArgument(
        "actor.actor_hidden: must be in [1, 65536] (got " +
        std::to_string(shape.actor_hidden()) + ")");
  PolicyNetOptions o;
  o.obs_dim = layout.dim;
  o.num_gus = layout.N;
  const int64_t h = shape.actor_hidden();
  o.hidden = {h, h};
  if (shape.gu_set() > 65536)
    return Status::InvalidArgument("actor.gu_set: must be in [0, 65536] (got " +
                                   std::to_string(shape.gu_set()) + ")");
  if (shape.pair_shared() || shape.vel_pool() || shape.gu_set() > 0) {
    o.gu_base = layout.gu_base;
    o.gu_stride = layout.gu_stride;
    o.pair_shared = shape.pair_shared();
    o.vel_pool = shape.vel_pool();
    o.gu_set = static_cast<int>(shape.gu_set());
  }
  o.residual = shape.residual();
  if (!o.residual.empty()) {
    std::unique_ptr<env::Policy> base;
    const Status st = env::MakeResidualBase(o.residual, &base);
    if (!st.ok())
      return Status::InvalidArgument("actor.residual: " + st.message());
  }
  GAMATR_RETURN_IF_ERROR(o.Validate());
  *out = o;
  return Status::Ok();
}

}  // namespace gamatr::rl
