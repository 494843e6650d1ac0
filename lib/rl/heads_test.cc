#include "rl/heads.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rl/actor.h"

namespace gamatr::rl {
namespace {

// Enumerates every subset of N GUs; returns the total probability of the
// feasible ones under PairingLogProb.
double FeasibleMass(const torch::Tensor& logits,
                    const std::vector<uint8_t>& allowed, int lo, int hi, int N,
                    int* num_feasible) {
  double total = 0;
  *num_feasible = 0;
  for (int mask = 0; mask < (1 << N); ++mask) {
    int count = 0;
    bool ok = true;
    std::vector<float> x(N);
    for (int n = 0; n < N; ++n) {
      x[n] = (mask >> n) & 1;
      if (x[n] && !allowed[n]) ok = false;
      count += static_cast<int>(x[n]);
    }
    if (!ok || count < lo || count > hi) continue;
    ++*num_feasible;
    torch::Tensor xt = torch::tensor(x).unsqueeze(0);
    torch::Tensor al =
        torch::tensor(std::vector<int64_t>(allowed.begin(), allowed.end()))
            .to(torch::kBool)
            .unsqueeze(0);
    torch::Tensor lp =
        PairingLogProb(logits.unsqueeze(0).to(torch::kFloat64), al, xt,
                       torch::tensor({static_cast<int64_t>(lo)}),
                       torch::tensor({static_cast<int64_t>(hi)}));
    total += std::exp(lp.item<double>());
  }
  return total;
}

TEST(HeadsTest, PairingProbabilitiesSumToOneOverFeasibleSets) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 40; ++trial) {
    const int N = 2 + static_cast<int>(rng() % 7);  // up to 8: 256 subsets
    std::vector<uint8_t> allowed(N);
    int free = 0;
    for (int n = 0; n < N; ++n) {
      allowed[n] = rng() % 4 != 0;
      free += allowed[n];
    }
    if (free == 0) {
      allowed[0] = 1;
      free = 1;
    }
    int hi = 1 + static_cast<int>(rng() % free);
    int lo = (trial % 3 == 0) ? hi : 1 + static_cast<int>(rng() % hi);
    torch::Tensor logits = torch::randn({N}) * 3;
    int feasible = 0;
    double mass = FeasibleMass(logits, allowed, lo, hi, N, &feasible);
    ASSERT_GT(feasible, 0);
    EXPECT_NEAR(mass, 1.0, 1e-9) << "N=" << N << " lo=" << lo << " hi=" << hi;
  }
}

// The fused log-probability and its gradient equal the composite's, in
// float and double, with GUs masked out and windows of every width; the
// gradient of the gradient (create_graph) too.
TEST(HeadsTest, PairingLogProbMatchesTheComposite) {
  torch::manual_seed(31);
  const int64_t B = 64, N = 16;
  for (auto dtype : {torch::kFloat32, torch::kFloat64}) {
    const torch::Tensor logits0 = (torch::randn({B, N}) * 3).to(dtype);
    const torch::Tensor allowed = torch::rand({B, N}) > 0.2;
    const torch::Tensor x =
        ((torch::rand({B, N}) > 0.6) & allowed).to(torch::kFloat32);
    const torch::Tensor taken = x.sum(1).to(torch::kLong);
    const torch::Tensor lo = (taken - torch::randint(0, 3, {B})).clamp_min(0);
    const torch::Tensor hi = taken + torch::randint(0, 4, {B});
    const torch::Tensor w = torch::randn({B}).to(dtype);
    torch::Tensor a = logits0.clone().requires_grad_(true);
    torch::Tensor b = logits0.clone().requires_grad_(true);
    const torch::Tensor fa = PairingLogProb(a, allowed, x, lo, hi);
    const torch::Tensor fb = PairingLogProbComposite(b, allowed, x, lo, hi);
    const double tol = dtype == torch::kFloat32 ? 1e-5 : 1e-12;
    EXPECT_LT((fa - fb).abs().max().item<double>(), tol);
    // First order: the fused backward (no graph of the gradient).
    const torch::Tensor g_fused =
        torch::autograd::grad({(fa * w).sum()}, {a}, {}, true, false)[0];
    const torch::Tensor g_ref =
        torch::autograd::grad({(fb * w).sum()}, {b}, {}, true, false)[0];
    EXPECT_LT((g_fused - g_ref).abs().max().item<double>(), tol);
    EXPECT_TRUE(torch::all(g_fused.masked_select(allowed.logical_not()) == 0)
                    .item<bool>());
    const torch::Tensor ga =
        torch::autograd::grad({(fa * w).sum()}, {a}, {}, true, true)[0];
    const torch::Tensor gb =
        torch::autograd::grad({(fb * w).sum()}, {b}, {}, true, true)[0];
    // Second order, along a fixed direction.
    const torch::Tensor v = torch::randn({B, N}).to(dtype);
    const torch::Tensor ha = torch::autograd::grad({(ga * v).sum()}, {a})[0];
    const torch::Tensor hb = torch::autograd::grad({(gb * v).sum()}, {b})[0];
    EXPECT_LT((ha - hb).abs().max().item<double>(), 10 * tol);
  }
}

TEST(HeadsTest, SamplerNeverDrawsAnInfeasibleSetAndMatchesProbabilities) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const int kSamples = 100000;
  int bad = 0;
  for (int s = 0; s < kSamples; ++s) {
    const int N = 1 + static_cast<int>(rng() % 16);
    std::vector<uint8_t> allowed(N), out(N);
    std::vector<double> p(N), u(N);
    int free = 0;
    for (int n = 0; n < N; ++n) {
      allowed[n] = rng() % 3 != 0;
      free += allowed[n];
      // Extreme probabilities too, to stress the conditioning.
      p[n] = (rng() % 5 == 0) ? (rng() % 2 ? 1e-9 : 1 - 1e-9) : U(rng);
      u[n] = U(rng);
    }
    if (free == 0) {
      allowed[0] = 1;
      free = 1;
    }
    int hi = 1 + static_cast<int>(rng() % free);
    int lo = (s % 4 == 0) ? free : 1 + static_cast<int>(rng() % hi);
    if (lo > hi) hi = lo;
    SamplePairing(p.data(), allowed.data(), N, lo, hi, u.data(), out.data());
    int count = 0;
    for (int n = 0; n < N; ++n) {
      if (out[n] && !allowed[n]) ++bad;
      count += out[n];
    }
    if (count < lo || count > hi) ++bad;
  }
  EXPECT_EQ(bad, 0);

  // Empirical frequencies of the 2^4 subsets match PairingLogProb.
  const int N = 4;
  std::vector<uint8_t> allowed = {1, 1, 0, 1};
  std::vector<double> p = {0.2, 0.7, 0.5, 0.9};
  std::vector<int> hits(1 << N, 0);
  std::vector<uint8_t> out(N);
  std::vector<double> u(N);
  const int draws = 200000;
  for (int i = 0; i < draws; ++i) {
    for (auto& x : u) x = U(rng);
    SamplePairing(p.data(), allowed.data(), N, 1, 2, u.data(), out.data());
    int mask = 0;
    for (int n = 0; n < N; ++n) mask |= out[n] << n;
    hits[mask]++;
  }
  torch::Tensor logits = torch::logit(torch::tensor(p));
  for (int mask = 0; mask < (1 << N); ++mask) {
    std::vector<float> x(N);
    int count = 0;
    bool ok = true;
    for (int n = 0; n < N; ++n) {
      x[n] = (mask >> n) & 1;
      count += static_cast<int>(x[n]);
      if (x[n] && !allowed[n]) ok = false;
    }
    if (!ok || count < 1 || count > 2) {
      EXPECT_EQ(hits[mask], 0);
      continue;
    }
    double prob =
        std::exp(PairingLogProb(
                     logits.unsqueeze(0),
                     torch::tensor({1, 1, 0, 1}).to(torch::kBool).unsqueeze(0),
                     torch::tensor(x).unsqueeze(0), torch::tensor({1L}),
                     torch::tensor({2L}))
                     .item<double>());
    double freq = static_cast<double>(hits[mask]) / draws;
    EXPECT_NEAR(freq, prob, 4 * std::sqrt(prob * (1 - prob) / draws) + 1e-4)
        << mask;
  }
}

ActionBatch RandomActions(int B, int N, std::mt19937* rng) {
  ActionBatch a;
  a.vel = torch::randn({B, 3});
  std::vector<float> x(B * N);
  std::vector<uint8_t> al(B * N);
  std::vector<int64_t> lo(B), hi(B), pw(B), bw(B);
  for (int b = 0; b < B; ++b) {
    int count = 0;
    for (int n = 0; n < N; ++n) {
      al[b * N + n] = 1;
      x[b * N + n] = (*rng)() % 2;
      count += static_cast<int>(x[b * N + n]);
    }
    if (count == 0) {
      x[b * N] = 1;
      count = 1;
    }
    lo[b] = 1;
    hi[b] = N;
    pw[b] = (*rng)() % 4;
    bw[b] = (*rng)() % 4;
  }
  a.pairing = torch::tensor(x).reshape({B, N});
  a.allowed = torch::tensor(std::vector<int64_t>(al.begin(), al.end()))
                  .reshape({B, N})
                  .to(torch::kBool);
  a.count_lo = torch::tensor(lo);
  a.count_hi = torch::tensor(hi);
  a.power = torch::tensor(pw);
  a.bandwidth = torch::tensor(bw);
  return a;
}

TEST(HeadsTest, KlOfPolicyWithItselfIsZeroWithZeroGradient) {
  torch::manual_seed(3);
  std::mt19937 rng(3);
  ActorOptions o;
  o.net.obs_dim = 7;
  o.net.num_gus = 5;
  o.net.hidden = {16, 16};
  o.output_gain = 1.0;  // non-trivial heads
  Actor actor(o);
  torch::Tensor obs = torch::randn({32, 7});
  ActionBatch a = RandomActions(32, 5, &rng);
  HeadOutputs old_h;
  torch::Tensor old_pair;
  {
    torch::NoGradGuard ng;
    old_h = actor->forward(obs).Detached();
    old_pair = ComputeLogProbs(old_h, a).pairing;
  }
  torch::Tensor kl = JointKl(old_h, actor->forward(obs), a, old_pair).mean();
  EXPECT_NEAR(kl.item<double>(), 0.0, 1e-6);
  auto grads =
      torch::autograd::grad({kl}, actor->parameters(), {}, false, false, true);
  for (const auto& g : grads) {
    if (g.defined()) {
      EXPECT_LT(g.abs().max().item<double>(), 1e-6);
    }
  }
}

TEST(HeadsTest, KlIsPositiveForAPerturbedPolicy) {
  torch::manual_seed(4);
  std::mt19937 rng(4);
  ActorOptions o{{6, 4, {8}}, 1.0};
  Actor a1(o);
  Actor a2(o);
  torch::Tensor obs = torch::randn({64, 6});
  ActionBatch act = RandomActions(64, 4, &rng);
  torch::NoGradGuard ng;
  HeadOutputs h1 = a1->forward(obs), h2 = a2->forward(obs);
  torch::Tensor old_pair = ComputeLogProbs(h1, act).pairing;
  torch::Tensor kl = JointKl(h1, h2, act, old_pair);
  EXPECT_TRUE((kl >= -1e-6).all().item<bool>());
  EXPECT_GT(kl.mean().item<double>(), 1e-3);
}

}  // namespace
}  // namespace gamatr::rl
