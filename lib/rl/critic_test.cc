#include "rl/critic.h"

#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "env/env.h"
#include "env/pairing.h"

namespace gamatr::rl {
namespace {

CriticOptions Opts(CriticKind k, int M, int N, bool gru = false,
                   bool margin = false) {
  CriticOptions o;
  o.kind = k;
  o.num_agents = M;
  o.num_gus = N;
  o.obs_dim = env::ObservationDim(M, N, margin);
  o.obs_margin = margin;
  o.hidden = 16;
  o.embed = 8;
  o.gru = gru;
  return o;
}

// Observations with agent m having paired GUs n with n % M == m.
torch::Tensor GraphObs(int B, int M, int N) {
  env::ObsLayout l = env::MakeObsLayout(M, N);
  torch::Tensor obs = torch::rand({B, M, l.dim}) * 2 - 1;
  for (int m = 0; m < M; ++m)
    for (int n = 0; n < N; ++n)
      obs.select(1, m)
          .select(1, l.gu_base + l.gu_stride * n + env::ObsLayout::kGuMine)
          .fill_(n % M == m ? 1.0 : 0.0);
  return obs;
}

TEST(CriticTest, AllKindsGiveOneValuePerAgent) {
  torch::manual_seed(7);
  for (CriticKind k :
       {CriticKind::kLocal, CriticKind::kMlp, CriticKind::kAttention,
        CriticKind::kGat, CriticKind::kGa}) {
    for (bool gru : {false, true}) {
      Critic c(Opts(k, 3, 7, gru));
      torch::Tensor obs = GraphObs(5 * 2, 3, 7).reshape({5, 2, 3, -1});
      torch::Tensor v = c->forward(obs, torch::zeros({5, 2}, torch::kBool));
      EXPECT_EQ(v.sizes(), (std::vector<int64_t>{5, 2, 3}))
          << CriticKindName(k);
      v.sum().backward();
      for (auto& p : c->parameters())
        ASSERT_TRUE(p.grad().defined() || !p.requires_grad());
    }
  }
}

TEST(CriticTest, GatWeightsSumToOneOverNeighboursAndVanishOffGraph) {
  torch::manual_seed(8);
  const int M = 2, N = 5;
  Critic c(Opts(CriticKind::kGat, M, N));
  torch::Tensor obs = GraphObs(4, M, N);
  torch::Tensor adj = c->Adjacency(obs);
  // UAV-UAV complete, UAV m - GU n iff n % M == m, self loops on GUs.
  for (int i = 0; i < M + N; ++i) {
    for (int j = 0; j < M + N; ++j) {
      bool want;
      if (i < M && j < M)
        want = true;
      else if (i < M)
        want = (j - M) % M == i;
      else if (j < M)
        want = (i - M) % M == j;
      else
        want = i == j;
      EXPECT_EQ(adj[0][i][j].item<bool>(), want) << i << "," << j;
    }
  }
  // Every head's view has the same graph: the last-step pairings are
  // start-of-step fields, kept in reduced rows.
  adj = adj.unsqueeze(1)
            .expand({4, M, M + N, M + N})
            .reshape({4 * M, M + N, M + N});
  EXPECT_TRUE(torch::equal(
      c->Adjacency(c->HeadViews(obs).reshape({4 * M, M, -1})), adj));
  c->forward(obs.unsqueeze(0), torch::zeros({1, 4}, torch::kBool));
  for (int layer = 0; layer < 2; ++layer) {
    // The second layer computes the UAV rows only: nothing reads the GUs'.
    const int rows = layer == 0 ? M + N : M;
    torch::Tensor alpha = c->gat_layer(layer)->last_alpha();
    ASSERT_EQ(alpha.sizes(), (std::vector<int64_t>{4 * M, rows, M + N}));
    EXPECT_TRUE(
        torch::allclose(alpha.sum(2), torch::ones({4 * M, rows}), 1e-6, 1e-6));
    torch::Tensor a = adj.narrow(1, 0, rows);
    EXPECT_EQ(alpha.masked_select(a.logical_not()).abs().max().item<float>(),
              0.0f);
    EXPECT_GT(alpha.masked_select(a).min().item<float>(), 0.0f);
  }
}

TEST(CriticTest, GatLayerRowsAreTheLeadingRowsOfTheFullLayer) {
  torch::manual_seed(11);
  GatLayer g(5, 8);
  torch::Tensor h = torch::randn({6, 7, 5}, torch::requires_grad());
  torch::Tensor adj = torch::rand({6, 7, 7}) > 0.5;
  adj.logical_or_(torch::eye(7, torch::kBool).unsqueeze(0));  // self-loops
  torch::Tensor full = g->forward(h, adj);
  torch::Tensor full_alpha = g->last_alpha();
  torch::Tensor part = g->forward(h, adj, 3);
  ASSERT_EQ(part.sizes(), (std::vector<int64_t>{6, 3, 8}));
  EXPECT_TRUE(torch::allclose(part, full.narrow(1, 0, 3), 1e-6, 1e-6));
  EXPECT_TRUE(torch::allclose(g->last_alpha(), full_alpha.narrow(1, 0, 3)));
  // The gradients through the leading rows match too.
  torch::Tensor w = torch::randn({6, 3, 8});
  auto gp = torch::autograd::grad({(part * w).sum()}, {h});
  auto gf = torch::autograd::grad({(full.narrow(1, 0, 3) * w).sum()}, {h});
  EXPECT_TRUE(torch::allclose(gp[0], gf[0], 1e-5, 1e-6));
}

TEST(CriticTest, GatLayerMatchesDefinition) {
  torch::manual_seed(9);
  GatLayer g(3, 4);
  torch::Tensor h = torch::randn({1, 3, 3});
  torch::Tensor adj = torch::tensor({1, 1, 0, 1, 1, 1, 0, 1, 1})
                          .reshape({1, 3, 3})
                          .to(torch::kBool);
  torch::Tensor out = g->forward(h, adj);
  auto params = g->named_parameters();
  torch::Tensor W = *params.find("w.weight");
  torch::Tensor a1 = *params.find("a_src"), a2 = *params.find("a_dst");
  for (int i = 0; i < 3; ++i) {
    torch::Tensor wi = W.matmul(h[0][i]);
    std::vector<torch::Tensor> e, wj;
    for (int j = 0; j < 3; ++j) {
      if (!adj[0][i][j].item<bool>()) continue;
      torch::Tensor w = W.matmul(h[0][j]);
      wj.push_back(w);
      // a^T [W h_i || W h_j] with a = [a1; a2]
      e.push_back(torch::leaky_relu(
          torch::cat({a1, a2}).dot(torch::cat({wi, w})), 0.2));
    }
    torch::Tensor alpha = torch::softmax(torch::stack(e), 0);
    torch::Tensor agg = torch::zeros({4});
    for (size_t k = 0; k < wj.size(); ++k) agg += alpha[k] * wj[k];
    EXPECT_TRUE(torch::allclose(out[0][i], torch::elu(agg), 1e-5, 1e-6)) << i;
  }
}

TEST(CriticTest, AttentionMatchesDirectComputation) {
  torch::manual_seed(10);
  SelfAttention att(4);
  torch::Tensor x = torch::randn({2, 3, 4});
  torch::Tensor out = att->forward(x);
  for (int b = 0; b < 2; ++b) {
    torch::Tensor q = att->q(x[b]), k = att->k(x[b]), v = att->v(x[b]);
    for (int i = 0; i < 3; ++i) {
      std::vector<double> s(3);
      double mx = -1e30;
      for (int j = 0; j < 3; ++j) {
        s[j] = q[i].dot(k[j]).item<double>() / 2.0;  // sqrt(d_k) = 2
        mx = std::max(mx, s[j]);
      }
      double z = 0;
      for (double& x_ : s) {
        x_ = std::exp(x_ - mx);
        z += x_;
      }
      torch::Tensor want = torch::zeros({4});
      for (int j = 0; j < 3; ++j) want += (s[j] / z) * v[j];
      EXPECT_TRUE(torch::allclose(out[b][i], want, 1e-5, 1e-6));
    }
  }
  EXPECT_TRUE(torch::allclose(att->last_weights().sum(2), torch::ones({2, 3}),
                              1e-6, 1e-6));
}

TEST(CriticTest, GruStateResetsAtEpisodeStarts) {
  torch::manual_seed(11);
  Critic c(Opts(CriticKind::kGa, 2, 4, /*gru=*/true));
  torch::Tensor obs = GraphObs(6, 2, 4).reshape({6, 1, 2, -1});
  torch::Tensor starts = torch::zeros({6, 1}, torch::kBool);
  starts[3][0] = true;
  torch::NoGradGuard ng;
  torch::Tensor v = c->forward(obs, starts);
  // Steps 3..5 after a reset equal a fresh run on steps 3..5.
  torch::Tensor fresh =
      c->forward(obs.narrow(0, 3, 3), torch::zeros({3, 1}, torch::kBool));
  EXPECT_TRUE(torch::allclose(v.narrow(0, 3, 3), fresh, 1e-6, 1e-6));
  // Without the reset the history matters.
  torch::Tensor carried = c->forward(obs, torch::zeros({6, 1}, torch::kBool));
  EXPECT_FALSE(torch::allclose(carried.narrow(0, 3, 3), fresh, 1e-6, 1e-6));
}

// One world of the leak test. Every agent takes the first `min_count` free
// GUs counted from a rotating offset (the last takes all that are free),
// except the agent at order position `target_pos` of the last step, which
// takes only the first free GU (variant 0) or only the last (variant 1).
// Returns the observations [T, 1, M, D] as the rollout records them (each
// agent's at its own turn) and the agent at `target_pos` in the last step.
struct LeakWorld {
  torch::Tensor obs;
  int target = -1;
  std::vector<int> order_pos;  // of the last step, per agent
};

LeakWorld PlayLeakWorld(const env::EnvParams& p, int T, int target_pos,
                        int variant) {
  env::BatchEnv::Options o;
  o.params = p;
  o.seed = 4242;
  std::unique_ptr<env::BatchEnv> env;
  EXPECT_TRUE(env::BatchEnv::Create(o, &env).ok());
  const int M = p.M, N = p.N, D = env->layout().dim;
  LeakWorld w;
  w.obs = torch::zeros({T, 1, M, D});
  std::vector<uint8_t> allowed(N), choice(N);
  std::vector<env::AgentAction> acts(M);
  for (int t = 0; t < T; ++t) {
    for (int k = 0; k < M; ++k) {
      const int a = env->Order(0)[k];
      env->Observe(0, a, w.obs[t][0][a].data_ptr<float>());
      env::PairingMask mask;
      mask.allowed = allowed.data();
      EXPECT_TRUE(env->Mask(0, a, &mask).ok());
      std::vector<int> free_gus;
      for (int n = 0; n < N; ++n)
        if (allowed[n]) free_gus.push_back(n);
      std::fill(choice.begin(), choice.end(), 0);
      if (t == T - 1 && k == target_pos) {
        w.target = a;
        choice[variant == 0 ? free_gus.front() : free_gus.back()] = 1;
      } else {
        const int F = static_cast<int>(free_gus.size());
        const int take = mask.must_take_all() ? F : mask.min_count;
        for (int i = 0; i < take; ++i)
          choice[free_gus[(i + 3 * t + a) % F]] = 1;
      }
      EXPECT_TRUE(env->SubmitPairing(0, a, choice.data()).ok());
      acts[a].agent = a;
      acts[a].velocity[0] = 0.4 * (a + 1) * (t % 2 ? 1 : -1);
      acts[a].velocity[1] = -0.3 * (a + 1);
      acts[a].velocity[2] = 0.2;
    }
    if (t == T - 1) {
      for (int a = 0; a < M; ++a)
        w.order_pos.push_back(env->OrderPosition(0, a));
    }
    EXPECT_TRUE(env->Advance(0, acts.data(), M).ok());
  }
  return w;
}

// The centralised critics' values by their definition, view by view: every
// head's view rows (HeadViews) encoded one by one, the GU nodes and the
// graph taken from those rows. Encode takes the same values from the two
// inputs each row can have and the per-sample parts; the values agree.
torch::Tensor ViewByViewValues(Critic& c, const torch::Tensor& obs) {
  const int64_t B = obs.size(0), M = obs.size(1);
  const CriticOptions& o = c->options();
  auto mods = c->named_children();
  auto seq = [&](const char* name) {
    return std::dynamic_pointer_cast<torch::nn::SequentialImpl>(mods[name]);
  };
  const torch::Tensor rows = c->HeadViews(obs).reshape({B * M, M, -1});
  const torch::Tensor ids = torch::eye(M).unsqueeze(0).expand({B * M, M, M});
  torch::Tensor u = seq("uav_enc")->forward(torch::cat({rows, ids}, 2));
  if (o.kind != CriticKind::kAttention) {
    const env::ObsLayout l = env::MakeObsLayout(M, o.num_gus, o.obs_margin);
    const int64_t N = o.num_gus;
    torch::Tensor g = torch::empty({B * M, N, o.embed});
    for (int64_t r = 0; r < B * M; ++r) {
      const torch::Tensor o0 = rows[r][0];
      torch::Tensor x = torch::empty({N, 3});
      for (int64_t n = 0; n < N; ++n) {
        const int64_t b = l.gu_base + l.gu_stride * n;
        x[n][0] = o0[l.own_pos] + 2 * o0[b + env::ObsLayout::kGuRelX];
        x[n][1] = o0[l.own_pos + 1] + 2 * o0[b + env::ObsLayout::kGuRelY];
        x[n][2] = o0[l.time];
      }
      g[r] = seq("gu_enc")->forward(x);
    }
    torch::Tensor h = torch::cat({u, g}, 1);
    const torch::Tensor adj = c->Adjacency(rows);
    h = h + c->gat_layer(0)(h, adj);
    u = h.narrow(1, 0, M) + c->gat_layer(1)(h, adj).narrow(1, 0, M);
  }
  std::vector<torch::Tensor> parts = {u, ids};
  if (o.kind != CriticKind::kGat)
    parts.push_back(
        std::dynamic_pointer_cast<SelfAttentionImpl>(mods["attn"])->forward(u));
  const torch::Tensor x = torch::cat(parts, 2).reshape({B, M, M, -1});
  torch::Tensor v = torch::empty({B, M});
  for (int64_t b = 0; b < B; ++b)
    for (int64_t m = 0; m < M; ++m)
      v[b][m] = seq("head")->forward(x[b][m][m]).squeeze();
  return v;
}

TEST(CriticTest, ViewsMatchTheirDefinition) {
  torch::manual_seed(23);
  for (int M : {2, 3, 4}) {
    const int N = 2 * M + 1, B = 6;
    for (CriticKind k :
         {CriticKind::kAttention, CriticKind::kGat, CriticKind::kGa}) {
      Critic c(Opts(k, M, N));
      torch::NoGradGuard ng;
      torch::Tensor obs = GraphObs(B, M, N);
      // Orders: agent m at position (m + b) mod M in sample b.
      const env::ObsLayout l = env::MakeObsLayout(M, N);
      for (int b = 0; b < B; ++b)
        for (int m = 0; m < M; ++m)
          obs[b][m][l.order] = static_cast<float>((m + b) % M) / (M - 1);
      const torch::Tensor want = ViewByViewValues(c, obs);
      const torch::Tensor got =
          c->forward(obs.unsqueeze(0), torch::zeros({1, B}, torch::kBool))[0];
      EXPECT_LT((got - want).abs().max().item<double>(), 1e-5)
          << CriticKindName(k) << " M=" << M;
      // Not trivially: the values vary over samples and heads.
      ASSERT_GT((want - want.mean()).abs().max().item<double>(), 1e-3);
    }
  }
}

// The critics' value of agent m is a baseline: it may depend on the state
// in which m acts, including the current-step actions of the agents before
// m in the step's order, but not on m's own action. Agents after m observe
// m's pairing (free flags, m's fresh broadcast), so any critic that feeds
// their observations into V_m unmasked would fail here.
TEST(CriticTest, ValueOfAnAgentDoesNotDependOnItsOwnCurrentAction) {
  const int T = 3;
  for (int M : {2, 3, 4}) {
    for (bool random_order : {false, true}) {
      env::EnvParams p;
      p.M = M;
      p.N = 2 * M + 1;
      p.T_max = 50;
      p.random_order = random_order;
      // The margin field reads the order: on with random orders.
      p.obs_margin = random_order;
      for (CriticKind k :
           {CriticKind::kLocal, CriticKind::kMlp, CriticKind::kAttention,
            CriticKind::kGat, CriticKind::kGa}) {
        for (bool gru : {false, true}) {
          torch::manual_seed(17);
          Critic c(Opts(k, M, p.N, gru, p.obs_margin));
          torch::NoGradGuard ng;
          const torch::Tensor starts = torch::zeros({T, 1}, torch::kBool);
          for (int pos = 0; pos < M - 1; ++pos) {
            LeakWorld a = PlayLeakWorld(p, T, pos, 0);
            LeakWorld b = PlayLeakWorld(p, T, pos, 1);
            ASSERT_EQ(a.target, b.target);
            ASSERT_FALSE(torch::equal(a.obs, b.obs));
            torch::Tensor va = c->forward(a.obs, starts)[T - 1][0];
            torch::Tensor vb = c->forward(b.obs, starts)[T - 1][0];
            const std::string what =
                std::string(CriticKindName(k)) + (gru ? "+gru" : "") +
                " M=" + std::to_string(M) +
                (random_order ? " random" : " fixed") + " target position " +
                std::to_string(pos) + " (agent " + std::to_string(a.target) +
                ")";
            for (int j = 0; j < M; ++j) {
              const float x = va[j].item<float>(), y = vb[j].item<float>();
              if (a.order_pos[j] <= pos) {
                // The target itself and every agent before it: bit for bit.
                EXPECT_EQ(std::memcmp(&x, &y, sizeof(float)), 0)
                    << what << ": V of agent " << j << " at position "
                    << a.order_pos[j] << " changed " << x << " -> " << y;
              } else if (a.order_pos[j] == pos + 1) {
                // The next agent sees the target's pairing, and its value
                // follows it.
                EXPECT_NE(x, y) << what << ": V of agent " << j
                                << " ignores the earlier agent's pairing";
              }
            }
          }
        }
      }
    }
  }
}

}  // namespace
}  // namespace gamatr::rl
