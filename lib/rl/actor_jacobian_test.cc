#include "rl/actor_jacobian.h"

#include <gtest/gtest.h>

#include <string>

#include "rl/trust_region.h"

namespace gamatr::rl {
namespace {

Actor TestActor(bool pair_shared, bool vel_pool, int gu_set,
                std::vector<int64_t> hidden) {
  torch::manual_seed(5);
  ActorOptions o;
  o.net.obs_dim = 23;
  o.net.num_gus = 6;
  o.net.gu_base = 2;
  o.net.gu_stride = 3;
  o.net.pair_shared = pair_shared;
  o.net.vel_pool = vel_pool;
  o.net.gu_set = gu_set;
  o.net.hidden = std::move(hidden);
  o.output_gain = 1.0;
  Actor a(o);
  torch::NoGradGuard no_grad;
  // Every parameter away from its init (zero biases, unit norms), so that
  // a term that ignored one would show.
  for (auto& kv : a->named_parameters())
    kv.value().add_(torch::randn_like(kv.value()) * 0.3);
  return a;
}

double RelErr(const torch::Tensor& got, const torch::Tensor& want) {
  return (got - want).norm().item<double>() /
         (want.norm().item<double>() + 1e-12);
}

// J v and J^T u equal LibTorch's forward- and reverse-mode autograd through
// ActorImpl::forward, with every combination of the GU terms and with one
// and two hidden layers.
TEST(ActorJacobianTest, MatchesAutograd) {
  for (int terms = 0; terms < 16; ++terms) {
    const bool pair_shared = terms & 1, vel_pool = terms & 2;
    const int gu_set = terms & 4 ? 5 : 0;
    std::vector<int64_t> hidden =
        terms & 8 ? std::vector<int64_t>{16} : std::vector<int64_t>{32, 16};
    SCOPED_TRACE("terms " + std::to_string(terms));
    Actor actor = TestActor(pair_shared, vel_pool, gu_set, hidden);
    const torch::Tensor obs = torch::randn({37, 23}) * 2;
    const std::vector<torch::Tensor> params = actor->parameters();
    const ActorJacobian jac(actor, obs);
    ASSERT_EQ(jac.num_params(), FlatParams(params).numel());
    const torch::Tensor v = torch::randn({jac.num_params()});
    const std::vector<torch::Tensor> want_jv =
        GaussNewtonProduct::JacobianVector(
            [&] { return actor->forward(obs).List(); }, params, v);
    const std::vector<torch::Tensor> got_jv = jac.Apply(v).List();
    ASSERT_EQ(got_jv.size(), want_jv.size());
    for (size_t i = 0; i < got_jv.size(); ++i) {
      ASSERT_EQ(got_jv[i].sizes(), want_jv[i].sizes()) << "output " << i;
      EXPECT_LT(RelErr(got_jv[i], want_jv[i]), 1e-5) << "J v, output " << i;
    }
    // J^T u against the gradient of <u, outputs>.
    std::vector<torch::Tensor> u;
    for (const auto& t : want_jv) u.push_back(torch::randn(t.sizes()));
    const std::vector<torch::Tensor> out = actor->forward(obs).List();
    torch::Tensor dot = torch::zeros({});
    for (size_t i = 0; i < out.size(); ++i) dot = dot + (out[i] * u[i]).sum();
    const torch::Tensor want_jtu = FlatGrad(dot, params);
    const torch::Tensor got_jtu = jac.Transpose(HeadOutputs::FromList(u));
    ASSERT_EQ(got_jtu.sizes(), want_jtu.sizes());
    // Parameter by parameter, so that a failure names the tensor.
    int64_t off = 0;
    for (const auto& kv : actor->named_parameters()) {
      const int64_t n = kv.value().numel();
      const torch::Tensor w = want_jtu.narrow(0, off, n);
      const torch::Tensor g = got_jtu.narrow(0, off, n);
      // The velocity pool's score bias has a zero gradient (a softmax is
      // shift-invariant): both sides are rounding noise there.
      if (kv.key() == "vel_pool_score.bias") {
        EXPECT_LT(g.abs().max().item<double>(), 1e-3);
      } else {
        EXPECT_LT(RelErr(g, w), 1e-5) << "J^T u, " << kv.key();
      }
      off += n;
    }
  }
}

// The Gauss-Newton product built on it equals the autograd one.
TEST(ActorJacobianTest, GaussNewtonProductMatches) {
  Actor actor = TestActor(true, true, 4, {32, 16});
  const torch::Tensor obs = torch::randn({20, 23});
  const std::vector<torch::Tensor> params = actor->parameters();
  const ActorJacobian jac(actor, obs);
  // H: a fixed positive diagonal per output.
  std::vector<torch::Tensor> diag;
  for (const auto& t : actor->forward(obs).List())
    diag.push_back(torch::rand(t.sizes()) + 0.1);
  auto h = [&](const std::vector<torch::Tensor>& x) {
    std::vector<torch::Tensor> y;
    for (size_t i = 0; i < x.size(); ++i) y.push_back(x[i] * diag[i]);
    return y;
  };
  const GaussNewtonProduct reference([&] { return actor->forward(obs).List(); },
                                     params, h);
  const torch::Tensor v = torch::randn({jac.num_params()});
  const torch::Tensor want = reference(v);
  const torch::Tensor got =
      jac.Transpose(HeadOutputs::FromList(h(jac.Apply(v).List())));
  EXPECT_LT(RelErr(got, want), 1e-5);
}

}  // namespace
}  // namespace gamatr::rl
