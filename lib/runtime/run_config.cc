#include "runtime/run_config.h"

#include "env/env.h"
#include "rl/actor_shape.h"

namespace gamatr::runtime {

namespace {

Status CheckCount(const char* field, uint32_t v) {
  if (v < 1 || v > 65536)
    return Status::InvalidArgument(std::string("run_config.") + field +
                                   ": must be in [1, 65536] (got " +
                                   std::to_string(v) + ")");
  return Status::Ok();
}

}  // namespace

Status ReadRunConfig(const msg::RunConfig& c, RunSetup* out) {
  if (c.run().empty())
    return Status::InvalidArgument("run_config.run: must not be empty");
  GAMATR_RETURN_IF_ERROR(CheckCount("turn_groups", c.turn_groups()));
  GAMATR_RETURN_IF_ERROR(CheckCount("turn_group_min", c.turn_group_min()));
  if (c.recorders() > kMaxRecorders)
    return Status::InvalidArgument("run_config.recorders: must be in [0, " +
                                   std::to_string(kMaxRecorders) + "] (got " +
                                   std::to_string(c.recorders()) + ")");
  if (!c.has_actor())
    return Status::InvalidArgument("run_config.actor: missing");
  RunSetup s;
  s.config = c;
  const std::map<std::string, std::string> env(c.env().begin(), c.env().end());
  GAMATR_RETURN_IF_ERROR(env::MakeParams(c.scenario(), env, &s.params)
                             .WithContext("run_config.env"));
  GAMATR_RETURN_IF_ERROR(
      rl::ActorNetOptions(c.actor(), env::MakeObsLayout(s.params), &s.net)
          .WithContext("run_config"));
  *out = std::move(s);
  return Status::Ok();
}

}  // namespace gamatr::runtime
