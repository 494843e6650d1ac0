#include "rl/gat_attention.h"

#include <gtest/gtest.h>

#include <vector>

namespace gamatr::rl {
namespace {

// A random graph with self-loops on every node.
torch::Tensor RandomAdjacency(int64_t B, int64_t S) {
  torch::Tensor adj = torch::rand({B, S, S}) > 0.6;
  return adj.logical_or(torch::eye(S, torch::kBool).unsqueeze(0));
}

struct Case {
  int64_t B, S, d, rows;
};

// Output, weights and the gradients of all three inputs against the
// composite of LibTorch ops.
TEST(GatAttentionTest, MatchesTheCompositeAndItsGradients) {
  torch::manual_seed(12);
  for (const Case c :
       {Case{5, 10, 64, 10}, Case{4, 10, 64, 2}, Case{3, 7, 13, 7},
        Case{2, 20, 8, 4}, Case{1, 1, 1, 1}}) {
    torch::Tensor wh = torch::randn({c.B, c.S, c.d}, torch::requires_grad());
    torch::Tensor as = torch::randn({c.d}, torch::requires_grad());
    torch::Tensor ad = torch::randn({c.d}, torch::requires_grad());
    torch::Tensor adj = RandomAdjacency(c.B, c.S);
    torch::Tensor w = torch::randn({c.B, c.rows, c.d});
    GatAttentionResult f = GatAttention(wh, as, ad, adj, c.rows);
    GatAttentionResult r = GatAttentionComposite(wh, as, ad, adj, c.rows);
    ASSERT_EQ(f.out.sizes(), r.out.sizes());
    ASSERT_EQ(f.alpha.sizes(), r.alpha.sizes());
    EXPECT_TRUE(torch::allclose(f.out, r.out, 1e-5, 1e-5))
        << c.S << "/" << c.rows;
    EXPECT_TRUE(torch::allclose(f.alpha, r.alpha, 1e-5, 1e-6));
    EXPECT_FALSE(f.alpha.requires_grad());
    auto gf = torch::autograd::grad({(f.out * w).sum()}, {wh, as, ad});
    auto gr = torch::autograd::grad({(r.out * w).sum()}, {wh, as, ad});
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(torch::allclose(gf[k], gr[k], 1e-4, 1e-5))
          << "input " << k << ", S " << c.S << ", rows " << c.rows << ": "
          << (gf[k] - gr[k]).abs().max().item<float>();
    }
  }
}

TEST(GatAttentionTest, TakesStridedInputsAndWiderAdjacency) {
  torch::manual_seed(13);
  // wh as a transposed view; adj with more rows than are computed.
  torch::Tensor base = torch::randn({3, 16, 9}, torch::requires_grad());
  torch::Tensor wh = base.transpose(1, 2);  // [3, 9, 16]
  torch::Tensor as = torch::randn({16}), ad = torch::randn({16});
  torch::Tensor adj = RandomAdjacency(3, 9);
  GatAttentionResult f = GatAttention(wh, as, ad, adj, 4);
  GatAttentionResult r = GatAttentionComposite(wh, as, ad, adj, 4);
  EXPECT_TRUE(torch::allclose(f.out, r.out, 1e-5, 1e-5));
  auto gf = torch::autograd::grad({f.out.sum()}, {base});
  auto gr = torch::autograd::grad({r.out.sum()}, {base});
  EXPECT_TRUE(torch::allclose(gf[0], gr[0], 1e-4, 1e-5));
}

TEST(GatAttentionTest, DoublesAndSecondDerivativesGoThroughTheComposite) {
  torch::manual_seed(14);
  torch::Tensor adj = RandomAdjacency(2, 5);
  torch::Tensor whd = torch::randn({2, 5, 4}, torch::kDouble);
  torch::Tensor asd = torch::randn({4}, torch::kDouble);
  torch::Tensor add = torch::randn({4}, torch::kDouble);
  EXPECT_TRUE(torch::equal(GatAttention(whd, asd, add, adj, 5).out,
                           GatAttentionComposite(whd, asd, add, adj, 5).out));
  torch::Tensor wh = torch::randn({2, 5, 4}, torch::requires_grad());
  torch::Tensor as = torch::randn({4}, torch::requires_grad());
  torch::Tensor ad = torch::randn({4}, torch::requires_grad());
  auto second = [&](bool fast) {
    torch::Tensor out = fast ? GatAttention(wh, as, ad, adj, 3).out
                             : GatAttentionComposite(wh, as, ad, adj, 3).out;
    auto g = torch::autograd::grad({out.pow(2).sum()}, {wh}, {},
                                   /*retain_graph=*/true,
                                   /*create_graph=*/true);
    return torch::autograd::grad({g[0].sum()}, {as})[0];
  };
  EXPECT_TRUE(torch::allclose(second(true), second(false), 1e-4, 1e-5));
}

TEST(GatAttentionTest, RejectsBadShapesNamingThem) {
  torch::Tensor wh = torch::zeros({2, 5, 4}), a = torch::zeros({4});
  torch::Tensor adj = RandomAdjacency(2, 5);
  EXPECT_THROW(GatAttention(wh, torch::zeros({3}), a, adj, 5), c10::Error);
  EXPECT_THROW(GatAttention(wh, a, a, adj.to(torch::kFloat), 5), c10::Error);
  EXPECT_THROW(GatAttention(wh, a, a, adj, 6), c10::Error);
  EXPECT_THROW(GatAttention(wh, a, a, adj.narrow(1, 0, 2), 3), c10::Error);
  try {
    GatAttention(wh.reshape({10, 4}), a, a, adj, 5);
    FAIL() << "no error";
  } catch (const c10::Error& e) {
    EXPECT_NE(std::string(e.what()).find("wh"), std::string::npos);
  }
}

}  // namespace
}  // namespace gamatr::rl
