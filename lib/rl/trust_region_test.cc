#include "rl/trust_region.h"

#include <gtest/gtest.h>

#include <memory>

#include "rl/actor.h"
#include "rl/heads.h"

namespace gamatr::rl {
namespace {

TEST(TrustRegionTest, ConjugateGradientSolvesSpdSystem) {
  torch::manual_seed(5);
  const int n = 20;
  torch::Tensor q = torch::randn({n, n}, torch::kFloat64);
  torch::Tensor A = q.matmul(q.t()) + n * torch::eye(n, torch::kFloat64);
  torch::Tensor b = torch::randn({n}, torch::kFloat64);
  torch::Tensor x = ConjugateGradient(
      [&](const torch::Tensor& v) { return A.matmul(v); }, b, n, 1e-20);
  EXPECT_LT((A.matmul(x) - b).abs().max().item<double>(), 1e-6);
  torch::Tensor exact = torch::linalg::solve(A, b, true);
  EXPECT_LT((x - exact).abs().max().item<double>(), 1e-6);
}

struct Fixture {
  Actor actor{nullptr};
  torch::Tensor obs;
  ActionBatch act;
  HeadOutputs old_h;
  LogProbs old_lp;
  torch::Tensor adv;
  Fixture() {
    torch::manual_seed(6);
    ActorOptions o{{5, 3, {6}}, 1.0};
    actor = Actor(o);
    actor->to(torch::kFloat64);
    obs = torch::randn({40, 5}, torch::kFloat64);
    act.vel = torch::randn({40, 3}, torch::kFloat64);
    act.pairing = (torch::rand({40, 3}) > 0.5).to(torch::kFloat64);
    act.pairing.select(1, 0).fill_(1.0);
    act.allowed = torch::ones({40, 3}, torch::kBool);
    act.count_lo = torch::ones({40}, torch::kLong);
    act.count_hi = torch::full({40}, 3, torch::kLong);
    act.power = torch::randint(0, 4, {40}, torch::kLong);
    act.bandwidth = torch::randint(0, 4, {40}, torch::kLong);
    torch::NoGradGuard ng;
    old_h = actor->forward(obs).Detached();
    old_lp = ComputeLogProbs(old_h, act);
    adv = torch::randn({40}, torch::kFloat64);
  }
  torch::Tensor Kl() {
    return JointKl(old_h, actor->forward(obs), act, old_lp.pairing).mean();
  }
  torch::Tensor Surrogate() {
    LogProbs lp = ComputeLogProbs(actor->forward(obs), act);
    return (torch::exp(lp.total - old_lp.total) * adv).mean();
  }
  // The surrogate's gradient and a one-forward line-search point on
  // `params`; the caller sets the Fisher product.
  TrustRegionProblem Problem(const std::vector<torch::Tensor>& params) {
    TrustRegionProblem pb;
    pb.params = params;
    pb.gradient = [this, params] {
      torch::Tensor l = Surrogate();
      return SurrogateGradient{l.item<double>(), FlatGrad(l, params)};
    };
    pb.evaluate = [this] {
      torch::NoGradGuard ng;
      LineSearchPoint pt;
      pt.surrogate = Surrogate().item<double>();
      pt.kl = pt.kl_max = Kl().item<double>();
      return pt;
    };
    return pb;
  }
};

TEST(TrustRegionTest, FisherVectorProductEqualsExplicitHessianProduct) {
  Fixture f;
  std::vector<torch::Tensor> params = f.actor->parameters();
  int64_t n = 0;
  for (auto& p : params) n += p.numel();
  // Explicit Hessian of the mean KL, row by row.
  torch::Tensor kl = f.Kl();
  torch::Tensor g = FlatGrad(kl, params, /*create_graph=*/true);
  torch::Tensor H = torch::zeros({n, n}, torch::kFloat64);
  for (int64_t i = 0; i < n; ++i) {
    H[i] = FlatGrad(g[i], params, false, /*retain_graph=*/true);
  }
  torch::Tensor v = torch::randn({n}, torch::kFloat64);
  torch::Tensor fvp =
      FisherVectorProduct([&] { return f.Kl(); }, params, v, 0.0);
  torch::Tensor direct = H.matmul(v);
  EXPECT_LT((fvp - direct).abs().max().item<double>(),
            1e-9 * (1 + direct.abs().max().item<double>()));
  // Damping adds damping * v.
  torch::Tensor damped =
      FisherVectorProduct([&] { return f.Kl(); }, params, v, 0.1);
  EXPECT_LT((damped - direct - 0.1 * v).abs().max().item<double>(), 1e-9);
}

TEST(TrustRegionTest, GaussNewtonProductOfOutputFisherEqualsKlHessian) {
  Fixture f;
  // Mixed count windows, and GUs not allowed, so that the pairing head's
  // truncation is exercised.
  f.act.allowed.select(1, 2).fill_(false);
  f.act.pairing.select(1, 2).fill_(0.0);
  f.act.count_hi.fill_(2);
  {
    torch::NoGradGuard ng;
    f.old_lp = ComputeLogProbs(f.old_h, f.act);
  }
  std::vector<torch::Tensor> params = f.actor->parameters();
  int64_t n = 0;
  for (auto& p : params) n += p.numel();
  const OutputFisher fisher(f.old_h, f.act);
  const GaussNewtonProduct gn(
      [&] { return f.actor->forward(f.obs).List(); }, params,
      [&](const std::vector<torch::Tensor>& u) {
        return fisher.Apply(HeadOutputs::FromList(u)).List();
      });
  for (int trial = 0; trial < 3; ++trial) {
    torch::Tensor v = torch::randn({n}, torch::kFloat64);
    torch::Tensor exact =
        FisherVectorProduct([&] { return f.Kl(); }, params, v, 0.0);
    torch::Tensor got = gn(v);
    EXPECT_LT((got - exact).abs().max().item<double>(),
              1e-9 * (1 + exact.abs().max().item<double>()))
        << "trial " << trial;
  }
  // A step on these products and a one-forward line search lands where the
  // closure form (double backprop) does.
  TrustRegionOptions o;
  o.kl_threshold = 0.01;  // the bound these cases were built for
  const torch::Tensor start = FlatParams(params);
  TrustRegionResult by_closures = TrustRegionStep(
      params, [&] { return f.Surrogate(); }, [&] { return f.Kl(); }, nullptr,
      o);
  ASSERT_TRUE(by_closures.accepted);
  const torch::Tensor end = FlatParams(params);
  SetFlatParams(params, start);
  TrustRegionProblem pb = f.Problem(params);
  // The product's graph belongs to the parameters it was built on.
  pb.fisher =
      GaussNewtonProduct([&] { return f.actor->forward(f.obs).List(); }, params,
                         [&](const std::vector<torch::Tensor>& u) {
                           return fisher.Apply(HeadOutputs::FromList(u)).List();
                         });
  TrustRegionResult r = TrustRegionStep(pb, o);
  ASSERT_TRUE(r.accepted);
  EXPECT_EQ(r.backtracks, by_closures.backtracks);
  EXPECT_LT((FlatParams(params) - end).abs().max().item<double>(), 1e-9);
  torch::NoGradGuard ng;
  EXPECT_LE(f.Kl().item<double>(), o.kl_threshold);
}

TEST(TrustRegionTest, CurvatureSetsTheStepSizeOfAnUnderestimatedFisher) {
  Fixture f;
  std::vector<torch::Tensor> params = f.actor->parameters();
  int64_t n = 0;
  for (auto& p : params) n += p.numel();
  const OutputFisher fisher(f.old_h, f.act);
  const GaussNewtonProduct::ForwardFn forward = [&] {
    return f.actor->forward(f.obs).List();
  };
  // The product's graph belongs to the parameters it was built on: one per
  // step.
  auto product = [&] {
    return std::make_unique<GaussNewtonProduct>(
        forward, params, [&](const std::vector<torch::Tensor>& u) {
          return fisher.Apply(HeadOutputs::FromList(u)).List();
        });
  };
  std::unique_ptr<GaussNewtonProduct> gn = product();
  auto curvature = [&](const torch::Tensor& v) {
    return fisher.Quadratic(HeadOutputs::FromList(
        GaussNewtonProduct::JacobianVector(forward, params, v)));
  };
  // <J v, H J v> is v^T (J^T H J v).
  torch::Tensor v = torch::randn({n}, torch::kFloat64);
  const double want = v.dot((*gn)(v)).item<double>();
  EXPECT_NEAR(curvature(v), want, 1e-9 * (1 + std::abs(want)));

  // A Fisher a quarter of the true one (as a subsample's can be along its
  // own solution) puts the full step at about four times the KL bound.
  const torch::Tensor start = FlatParams(params);
  TrustRegionProblem pb = f.Problem(params);
  pb.fisher = [&](const torch::Tensor& x) { return 0.25 * (*gn)(x); };
  TrustRegionOptions o;
  o.cg_damping = 1e-3;
  o.kl_threshold = 1e-3;  // where the KL is close to its quadratic model
  o.ls_kl_rescale = 0;    // plain backtracking
  TrustRegionResult low = TrustRegionStep(pb, o);
  ASSERT_TRUE(low.accepted);
  EXPECT_GE(low.backtracks, 4);

  // The KL rescale: the second trial is the quadratic model's fraction of
  // the first, from the first trial's KL, and fits. (Here the KL grows
  // faster than the quadratic far out, so the second trial falls short of
  // the bound more than 0.95^2 would.)
  SetFlatParams(params, start);
  gn = product();
  o.ls_kl_rescale = 0.95;
  TrustRegionResult rescaled = TrustRegionStep(pb, o);
  ASSERT_TRUE(rescaled.accepted);
  EXPECT_EQ(rescaled.backtracks, 2) << rescaled.kl;
  EXPECT_LE(rescaled.kl, o.kl_threshold);
  EXPECT_GT(rescaled.kl, 0.5 * o.kl_threshold);

  // With the true curvature for the step size the first trial fits.
  SetFlatParams(params, start);
  gn = product();
  // With the true curvature for the step size the first trial fits.
  pb.curvature = curvature;
  TrustRegionResult r = TrustRegionStep(pb, o);
  ASSERT_TRUE(r.accepted);
  EXPECT_EQ(r.backtracks, 1) << r.kl;
  EXPECT_LE(r.kl, o.kl_threshold);
  EXPECT_GT(r.kl, 0.5 * o.kl_threshold);
}

TEST(TrustRegionTest, OneStepImprovesSurrogateWithinKl) {
  Fixture f;
  std::vector<torch::Tensor> params = f.actor->parameters();
  double before = f.Surrogate().item<double>();
  torch::Tensor old_flat = FlatParams(params);
  TrustRegionOptions o;
  o.kl_threshold = 0.01;  // the bound these cases were built for
  TrustRegionResult r = TrustRegionStep(
      params, [&] { return f.Surrogate(); }, [&] { return f.Kl(); }, nullptr,
      o);
  ASSERT_TRUE(r.accepted);
  torch::NoGradGuard ng;
  double after = f.Surrogate().item<double>();
  double kl = f.Kl().item<double>();
  EXPECT_GT(after, before);
  EXPECT_LE(kl, o.kl_threshold);
  EXPECT_GT(kl, 0.0);
  EXPECT_NEAR(after - before, r.improvement, 1e-12);
  EXPECT_GE(
      r.improvement / (r.expected * std::pow(o.ls_coef, r.backtracks - 1)),
      o.accept_ratio);
  EXPECT_GT((FlatParams(params) - old_flat).abs().max().item<double>(), 0.0);
}

TEST(TrustRegionTest, RejectedStepRestoresParameters) {
  Fixture f;
  std::vector<torch::Tensor> params = f.actor->parameters();
  torch::Tensor old_flat = FlatParams(params);
  TrustRegionOptions o;
  o.kl_threshold = 0.01;  // the bound these cases were built for
  o.accept_ratio = 1e9;   // unreachable
  TrustRegionResult r = TrustRegionStep(
      params, [&] { return f.Surrogate(); }, [&] { return f.Kl(); }, nullptr,
      o);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.backtracks, o.ls_steps);
  EXPECT_TRUE(torch::equal(FlatParams(params), old_flat));
}

}  // namespace
}  // namespace gamatr::rl
