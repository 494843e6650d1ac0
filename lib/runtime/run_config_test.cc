#include "runtime/run_config.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "rl/learner.h"
#include "rl/options.h"
#include "runtime/learner_service.h"

namespace gamatr::runtime {
namespace {

RunSpec Spec() {
  RunSpec s;
  s.run = "rc";
  s.scenario = "paper-3x9";
  s.env["T_max"] = "40";
  s.seed = 9;
  return s;
}

// A net's parameters: names and shapes, in order, and its residual base
// as a last entry ("residual NAME", no shape) when it has one.
using Shapes = std::vector<std::pair<std::string, std::vector<int64_t>>>;

// The parameters of the net a sim builds from the run config a learner
// with `o` sends, after the wire.
Shapes SimNet(const rl::TrainOptions& o) {
  msg::Control sent;
  *sent.mutable_run_config() = FromTrainOptions(Spec(), o);
  msg::Control got;
  EXPECT_TRUE(got.ParseFromString(sent.SerializeAsString()));
  RunSetup setup;
  const Status s = ReadRunConfig(got.run_config(), &setup);
  EXPECT_TRUE(s.ok()) << s.message();
  Shapes out;
  if (!s.ok()) return out;
  const rl::PolicyNet net(setup.net);
  for (const auto& p : net.Parameters()) out.emplace_back(p.name, p.shape);
  if (net.residual_base())
    out.emplace_back("residual " + net.options().residual,
                     std::vector<int64_t>{});
  return out;
}

// The parameters of the learner's actors with `o`.
Shapes LearnerNet(const rl::TrainOptions& o) {
  RunSpec spec = Spec();
  env::EnvParams p;
  EXPECT_TRUE(env::MakeParams(spec.scenario, spec.env, &p).ok());
  std::unique_ptr<rl::Learner> l;
  const Status s = rl::Learner::Create(o, p, spec.seed, &l);
  EXPECT_TRUE(s.ok()) << s.message();
  Shapes out;
  if (!l) return out;
  for (const auto& kv : l->actor(0)->named_parameters())
    out.emplace_back(kv.key(), kv.value().sizes().vec());
  const std::string& residual = l->actor(0)->options().net.residual;
  if (!residual.empty())
    out.emplace_back("residual " + residual, std::vector<int64_t>{});
  return out;
}

// Each field of the actor's shape is set by the train option of its name,
// changes the net, and reaches a sim's net as the learner's actors have it:
// a field one side does not handle fails here.
TEST(RunConfigTest, EveryActorShapeFieldShapesTheLearnersAndTheSimsNetAlike) {
  const rl::TrainOptions base;
  const Shapes base_net = SimNet(base);
  ASSERT_FALSE(base_net.empty());
  ASSERT_EQ(base_net, LearnerNet(base));
  const auto* d = msg::ActorShape::descriptor();
  ASSERT_GT(d->field_count(), 0);
  rl::TrainOptions all;
  for (int i = 0; i < d->field_count(); ++i) {
    const auto* f = d->field(i);
    SCOPED_TRACE(f->name());
    using FD = google::protobuf::FieldDescriptor;
    const std::string value = f->cpp_type() == FD::CPPTYPE_BOOL     ? "true"
                              : f->cpp_type() == FD::CPPTYPE_STRING ? "greedy"
                                                                    : "24";
    rl::TrainOptions o;
    const Status s = rl::ApplyTrainOverride(f->name(), value, &o);
    ASSERT_TRUE(s.ok()) << "no train option sets the shape's field: "
                        << s.message();
    ASSERT_TRUE(rl::ApplyTrainOverride(f->name(), value, &all).ok());
    const Shapes sim = SimNet(o);
    EXPECT_NE(sim, base_net) << "the field does not change the sim's net";
    EXPECT_EQ(sim, LearnerNet(o))
        << "the learner's actor and the sim's net differ";
  }
  EXPECT_EQ(SimNet(all), LearnerNet(all));
}

TEST(RunConfigTest, CarriesTheRunsIdentityAndTurnGroups) {
  rl::TrainOptions o;
  o.turn_groups = 3;
  o.turn_group_min = 5;
  RunSpec spec = Spec();
  spec.recorders = 2;
  RunSetup setup;
  ASSERT_TRUE(ReadRunConfig(FromTrainOptions(spec, o), &setup).ok());
  EXPECT_EQ(setup.config.recorders(), 2u);
  EXPECT_EQ(setup.config.run(), "rc");
  EXPECT_EQ(setup.config.seed(), 9u);
  EXPECT_EQ(setup.config.turn_groups(), 3u);
  EXPECT_EQ(setup.config.turn_group_min(), 5u);
  EXPECT_EQ(setup.params.M, 3);
  EXPECT_EQ(setup.params.T_max, 40);
  EXPECT_EQ(setup.net.obs_dim, env::ObservationDim(setup.params));
}

TEST(RunConfigTest, NamesTheBadField) {
  const msg::RunConfig good = FromTrainOptions(Spec(), rl::TrainOptions());
  struct Case {
    const char* want;
    void (*spoil)(msg::RunConfig*);
  };
  const Case cases[] = {
      {"run_config.run", [](msg::RunConfig* c) { c->clear_run(); }},
      {"run_config.turn_groups",
       [](msg::RunConfig* c) { c->set_turn_groups(0); }},
      {"run_config.turn_group_min",
       [](msg::RunConfig* c) { c->set_turn_group_min(70000); }},
      {"run_config.recorders: must be in [0, 64] (got 65)",
       [](msg::RunConfig* c) { c->set_recorders(65); }},
      {"run_config.actor", [](msg::RunConfig* c) { c->clear_actor(); }},
      {"actor.actor_hidden",
       [](msg::RunConfig* c) { c->mutable_actor()->set_actor_hidden(0); }},
      {"actor.residual: 'random' has no deterministic action",
       [](msg::RunConfig* c) { c->mutable_actor()->set_residual("random"); }},
      {"run_config.env: T_max",
       [](msg::RunConfig* c) { (*c->mutable_env())["T_max"] = "x"; }},
      {"run_config.env: no_such",
       [](msg::RunConfig* c) { (*c->mutable_env())["no_such"] = "1"; }},
      {"run_config.env", [](msg::RunConfig* c) { c->set_scenario("nope"); }},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.want);
    msg::RunConfig c = good;
    k.spoil(&c);
    RunSetup setup;
    const Status s = ReadRunConfig(c, &setup);
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.message().find(k.want), std::string::npos) << s.message();
  }
}

}  // namespace
}  // namespace gamatr::runtime
