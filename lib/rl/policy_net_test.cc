#include "rl/policy_net.h"

#include <gtest/gtest.h>

#include "rl/actor.h"
#include "rl/heads.h"

namespace gamatr::rl {
namespace {

Actor RandomActor(int D, int N, int gu_base = 0, int gu_stride = 0,
                  bool pair_shared = false, bool vel_pool = false,
                  int gu_set = 0) {
  torch::manual_seed(11);
  ActorOptions o;
  o.net.obs_dim = D;
  o.net.num_gus = N;
  o.net.gu_base = gu_base;
  o.net.gu_stride = gu_stride;
  o.net.pair_shared = pair_shared;
  o.net.vel_pool = vel_pool;
  o.net.gu_set = gu_set;
  o.net.hidden = {32, 16};
  o.output_gain = 1.0;  // logits of order 1, not 0.01
  Actor a(o);
  torch::NoGradGuard no_grad;
  // LayerNorm affine parameters away from (1, 0), so that a mix-up of
  // weight and bias would show.
  for (auto& kv : a->named_parameters())
    if (kv.key().find("norm") != std::string::npos ||
        kv.key().find("body.2") != std::string::npos ||
        kv.key().find("body.5") != std::string::npos)
      kv.value().add_(torch::randn_like(kv.value()) * 0.3);
  a->named_parameters()["log_std"].copy_(torch::tensor({-0.3f, 0.1f, -1.f}));
  return a;
}

// The Eigen forward pass gives the LibTorch actor's head outputs, with
// and without the pairing term shared over GUs and the velocity term
// pooled over them, and the term through a hidden layer over them (GU
// blocks of 3 floats from 2 in a 23-float observation).
TEST(PolicyNetTest, ForwardMatchesTheTorchActor) {
  for (int terms = 0; terms < 8; ++terms) {
    const bool pair_shared = terms & 1, vel_pool = terms & 2;
    const int gu_set = terms & 4 ? 5 : 0;
    SCOPED_TRACE("pair_shared " + std::to_string(pair_shared) + " vel_pool " +
                 std::to_string(vel_pool) + " gu_set " +
                 std::to_string(gu_set));
    const int D = 23, N = 6, K = 9;
    Actor actor =
        RandomActor(D, N, 2, terms ? 3 : 0, pair_shared, vel_pool, gu_set);
    PolicyNet net;
    ASSERT_TRUE(CopyToPolicyNet(actor, &net).ok());
    torch::Tensor obs = torch::randn({K, D}) * 2;
    HeadOutputs h;
    {
      torch::NoGradGuard no_grad;
      h = actor->forward(obs);
    }
    PolicyHeads p;
    net.Forward(obs.data_ptr<float>(), K, &p);
    auto close = [](const torch::Tensor& t, const std::vector<float>& v,
                    const char* what) {
      torch::Tensor c = t.contiguous();
      ASSERT_EQ(static_cast<size_t>(c.numel()), v.size()) << what;
      for (size_t i = 0; i < v.size(); ++i)
        EXPECT_NEAR(c.data_ptr<float>()[i], v[i], 1e-4) << what << " " << i;
    };
    close(h.vel_mean, p.vel_mean, "vel_mean");
    close(h.pair_logits, p.pair_logits, "pair_logits");
    close(h.power_logits, p.power_logits, "power_logits");
    close(h.bw_logits, p.bw_logits, "bw_logits");
    close(h.vel_log_std[0], p.log_std, "log_std");
    const int stride = 3;
    if (pair_shared) {
      // The shared term: the logits less those of the same net without it
      // are one linear map of each GU's block, the same map for every GU.
      torch::NoGradGuard no_grad;
      torch::Tensor w = actor->named_parameters()["pair_gu.weight"];
      torch::Tensor b = actor->named_parameters()["pair_gu.bias"];
      ASSERT_EQ(w.sizes(), (std::vector<int64_t>{1, stride}));
      PolicyNet flat = net;
      std::vector<float> zero(stride + 1, 0.f);
      ASSERT_TRUE(flat.Set("pair_gu.weight", {1, stride}, zero.data()).ok());
      ASSERT_TRUE(flat.Set("pair_gu.bias", {1}, zero.data()).ok());
      PolicyHeads q;
      flat.Forward(obs.data_ptr<float>(), K, &q);
      for (int k = 0; k < K; ++k) {
        for (int n = 0; n < N; ++n) {
          float want = b[0].item<float>();
          for (int i = 0; i < stride; ++i)
            want += w[0][i].item<float>() *
                    obs[k][2 + stride * n + i].item<float>();
          EXPECT_NEAR(p.pair_logits[k * N + n] - q.pair_logits[k * N + n], want,
                      1e-5)
              << "env " << k << " GU " << n;
        }
      }
    }
    if (gu_set) {
      EXPECT_EQ(net.Parameters().back().name, "gu_set_out.bias");
      EXPECT_EQ(net.Parameters().back().shape, (std::vector<int64_t>{11}));
    }
    if (vel_pool && !gu_set) {
      // The pooled term, by hand: the velocity mean less that of the same
      // net without it is vel_pool(sum_n w_n block_n), w = softmax of
      // vel_pool_score over the GUs.
      EXPECT_EQ(net.Parameters().back().name, "vel_pool.bias");
      torch::NoGradGuard no_grad;
      auto named = actor->named_parameters();
      torch::Tensor ws = named["vel_pool_score.weight"];
      torch::Tensor bs = named["vel_pool_score.bias"];
      torch::Tensor wv = named["vel_pool.weight"];
      torch::Tensor bv = named["vel_pool.bias"];
      ASSERT_EQ(wv.sizes(), (std::vector<int64_t>{3, stride}));
      PolicyNet flat = net;
      std::vector<float> zero(3 * stride, 0.f);
      ASSERT_TRUE(flat.Set("vel_pool.weight", {3, stride}, zero.data()).ok());
      ASSERT_TRUE(flat.Set("vel_pool.bias", {3}, zero.data()).ok());
      PolicyHeads q;
      flat.Forward(obs.data_ptr<float>(), K, &q);
      for (int k = 0; k < K; ++k) {
        std::vector<double> score(N);
        double mx = -1e300, z = 0;
        for (int n = 0; n < N; ++n) {
          score[n] = bs[0].item<float>();
          for (int i = 0; i < stride; ++i)
            score[n] += ws[0][i].item<float>() *
                        obs[k][2 + stride * n + i].item<float>();
          mx = std::max(mx, score[n]);
        }
        for (int n = 0; n < N; ++n) z += score[n] = std::exp(score[n] - mx);
        std::vector<double> pooled(stride, 0.0);
        for (int n = 0; n < N; ++n)
          for (int i = 0; i < stride; ++i)
            pooled[i] +=
                score[n] / z * obs[k][2 + stride * n + i].item<float>();
        for (int j = 0; j < 3; ++j) {
          double want = bv[j].item<float>();
          for (int i = 0; i < stride; ++i)
            want += wv[j][i].item<float>() * pooled[i];
          EXPECT_NEAR(p.vel_mean[k * 3 + j] - q.vel_mean[k * 3 + j], want, 1e-5)
              << "env " << k << " axis " << j;
        }
      }
    }
  }
}

// The joint log-probability of a row equals ComputeLogProbs' (the
// learner's), with masks and count windows that truncate the pairing.
TEST(PolicyNetTest, JointLogProbMatchesComputeLogProbs) {
  const int D = 11, N = 5, K = 6;
  Actor actor = RandomActor(D, N);
  PolicyNet net;
  ASSERT_TRUE(CopyToPolicyNet(actor, &net).ok());
  torch::Tensor obs = torch::randn({K, D});
  PolicyHeads p;
  net.Forward(obs.data_ptr<float>(), K, &p);
  std::vector<float> vel = {0.1f, -0.4f, 0.9f,  1.5f, 0.f,  -2.f,
                            0.3f, 0.3f,  0.3f,  -1.f, 1.f,  0.f,
                            0.5f, 0.5f,  -0.5f, 2.f,  -2.f, 0.1f};
  std::vector<uint8_t> allowed = {1, 1, 1, 1, 1,  // all
                                  1, 0, 1, 0, 1,  // three
                                  0, 0, 1, 1, 0,  // two
                                  1, 1, 1, 1, 1, 1, 1, 0, 1, 1, 1, 0, 0, 0, 0};
  std::vector<uint8_t> pairing = {1, 0, 1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 1, 0, 0,
                                  0, 0, 0, 0, 0, 1, 1, 0, 1, 1, 1, 0, 0, 0, 0};
  std::vector<int> lo = {0, 1, 1, 0, 2, 1}, hi = {5, 2, 1, 3, 4, 1};
  std::vector<int> power = {0, 1, 2, 3, 0, 2}, bw = {3, 2, 1, 0, 1, 1};
  ActionBatch a;
  a.vel = torch::from_blob(vel.data(), {K, 3}, torch::kFloat32);
  a.pairing = torch::from_blob(pairing.data(), {K, N}, torch::kUInt8)
                  .to(torch::kFloat32);
  a.allowed =
      torch::from_blob(allowed.data(), {K, N}, torch::kUInt8).to(torch::kBool);
  a.count_lo = torch::tensor(std::vector<int64_t>(lo.begin(), lo.end()));
  a.count_hi = torch::tensor(std::vector<int64_t>(hi.begin(), hi.end()));
  a.power = torch::tensor(std::vector<int64_t>(power.begin(), power.end()));
  a.bandwidth = torch::tensor(std::vector<int64_t>(bw.begin(), bw.end()));
  torch::Tensor want;
  {
    torch::NoGradGuard no_grad;
    want = ComputeLogProbs(actor->forward(obs), a).total;
  }
  for (int k = 0; k < K; ++k) {
    const float got =
        JointLogProbRow(p, k, N, &vel[3 * k], &pairing[N * k], &allowed[N * k],
                        lo[k], hi[k], power[k], bw[k]);
    EXPECT_NEAR(got, want[k].item<float>(), 1e-4) << "row " << k;
  }
}

TEST(PolicyNetTest, SetNamesTheTensorItRefuses) {
  PolicyNetOptions o;
  o.obs_dim = 4;
  o.num_gus = 2;
  o.hidden = {3};
  PolicyNet net(o);
  std::vector<float> w(12, 1.f);
  EXPECT_TRUE(net.Set("body.0.weight", {3, 4}, w.data()).ok());
  Status s = net.Set("body.0.weight", {4, 3}, w.data());
  EXPECT_NE(s.message().find("'body.0.weight' has the wrong shape"),
            std::string::npos)
      << s.message();
  s = net.Set("body.1.weight", {3, 4}, w.data());
  EXPECT_NE(s.message().find("unknown tensor 'body.1.weight'"),
            std::string::npos)
      << s.message();
  // The names, order and shapes are the torch actor's, with and without
  // the terms over GU blocks (of 1 float from 1 in a 4-float observation).
  for (int terms = 0; terms < 4; ++terms) {
    SCOPED_TRACE("terms " + std::to_string(terms));
    ActorOptions ao;
    ao.net.obs_dim = 4;
    ao.net.num_gus = 2;
    ao.net.hidden = {3};
    ao.net.gu_base = 1;
    ao.net.gu_stride = terms ? 1 : 0;
    ao.net.pair_shared = terms & 1;
    ao.net.vel_pool = terms & 2;
    PolicyNetOptions no = o;
    no.gu_base = ao.net.gu_base;
    no.gu_stride = ao.net.gu_stride;
    no.pair_shared = ao.net.pair_shared;
    no.vel_pool = ao.net.vel_pool;
    PolicyNet shaped(no);
    Actor actor(ao);
    auto named = actor->named_parameters();
    const auto params = shaped.Parameters();
    ASSERT_EQ(params.size(), named.size());
    for (size_t i = 0; i < params.size(); ++i) {
      EXPECT_EQ(params[i].name, named[i].key());
      EXPECT_EQ(c10::IntArrayRef(params[i].shape), named[i].value().sizes());
    }
  }
}

// Validate names the field that is out of range; the terms over GU blocks
// need blocks inside the observation.
TEST(PolicyNetTest, ValidateNamesTheField) {
  PolicyNetOptions o;
  o.obs_dim = 7;
  o.num_gus = 2;
  o.hidden = {3};
  EXPECT_TRUE(o.Validate().ok());
  auto message = [](const PolicyNetOptions& x) {
    return x.Validate().message();
  };
  PolicyNetOptions b = o;
  b.obs_dim = 0;
  EXPECT_EQ(message(b), "policy net: obs_dim: must be >= 1");
  b = o;
  b.hidden = {3, 0};
  EXPECT_EQ(message(b), "policy net: hidden: every width must be >= 1");
  b = o;
  b.pair_shared = true;
  EXPECT_EQ(message(b), "policy net: gu_stride: must be >= 1 with pair_shared");
  b = o;
  b.vel_pool = true;
  EXPECT_EQ(message(b), "policy net: gu_stride: must be >= 1 with vel_pool");
  b.gu_base = 1;
  b.gu_stride = 3;  // blocks [1, 4) and [4, 7): inside
  EXPECT_TRUE(b.Validate().ok()) << message(b);
  b.gu_base = 2;  // [5, 8) ends past 7
  EXPECT_EQ(message(b),
            "policy net: gu_base: the GU blocks end past obs_dim (7)");
  b = o;
  b.gu_set = 4;
  EXPECT_EQ(message(b), "policy net: gu_stride: must be >= 1 with gu_set");
  b.gu_set = -1;
  EXPECT_EQ(message(b), "policy net: gu_set: must be >= 0 (0: none)");
}

}  // namespace
}  // namespace gamatr::rl
