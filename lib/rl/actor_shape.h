// The actor's shape as a run carries it (msg::ActorShape) -> the options of
// the net that acts and learns with it. The learner builds its LibTorch
// actors from ActorNetOptions and every sim its PolicyNet, so the two
// cannot be built from different readings of the shape.
// Thread safety: pure function.
#ifndef GAMATR_RL_ACTOR_SHAPE_H_
#define GAMATR_RL_ACTOR_SHAPE_H_

#include "common/status.h"
#include "env/env.h"
#include "gamatr.pb.h"
#include "rl/policy_net.h"

namespace gamatr::rl {

// The net of `shape` over observations of `layout`: hidden widths
// {actor_hidden, actor_hidden}; the GU blocks' place (gu_base, gu_stride)
// is set only when a term over the blocks is on, and zero otherwise. The
// error names the shape's field ("actor.actor_hidden").
Status ActorNetOptions(const msg::ActorShape& shape,
                       const env::ObsLayout& layout, PolicyNetOptions* out);

}  // namespace gamatr::rl

#endif  // GAMATR_RL_ACTOR_SHAPE_H_
