#include "rl/batched_matmul.h"

#include <gtest/gtest.h>

#include <vector>

namespace gamatr::rl {
namespace {

struct Shape {
  int64_t B, n, k, m;
};

// Value and both gradients against torch::matmul, for shapes with and
// without a remainder of the eight-wide dot products.
TEST(BatchedMatmulTest, MatchesTorchMatmulAndItsGradients) {
  torch::manual_seed(3);
  for (const Shape s : {Shape{7, 10, 10, 64}, Shape{5, 3, 5, 13},
                        Shape{1, 1, 1, 1}, Shape{4, 2, 20, 9}}) {
    torch::Tensor a = torch::randn({s.B, s.n, s.k}, torch::requires_grad());
    torch::Tensor b = torch::randn({s.B, s.k, s.m}, torch::requires_grad());
    torch::Tensor w = torch::randn({s.B, s.n, s.m});
    torch::Tensor c = BatchedMatmul(a, b);
    torch::Tensor ref = torch::matmul(a, b);
    ASSERT_EQ(c.sizes(), ref.sizes());
    EXPECT_TRUE(torch::allclose(c, ref, 1e-5, 1e-5)) << s.n << "x" << s.m;
    auto g = torch::autograd::grad({(c * w).sum()}, {a, b});
    auto gr = torch::autograd::grad({(ref * w).sum()}, {a, b});
    EXPECT_TRUE(torch::allclose(g[0], gr[0], 1e-5, 1e-5)) << s.n << "x" << s.m;
    EXPECT_TRUE(torch::allclose(g[1], gr[1], 1e-5, 1e-5)) << s.n << "x" << s.m;
  }
}

TEST(BatchedMatmulTest, TakesStridedInputsAndOneSidedGradients) {
  torch::manual_seed(4);
  torch::Tensor at = torch::randn({3, 6, 4}, torch::requires_grad());
  torch::Tensor a = at.transpose(1, 2);        // [3, 4, 6], not contiguous
  torch::Tensor b = torch::randn({3, 6, 11});  // no gradient wanted
  torch::Tensor c = BatchedMatmul(a, b);
  EXPECT_TRUE(torch::allclose(c, torch::matmul(a, b), 1e-5, 1e-5));
  auto g = torch::autograd::grad({c.sum()}, {at});
  auto gr = torch::autograd::grad({torch::matmul(a, b).sum()}, {at});
  EXPECT_TRUE(torch::allclose(g[0], gr[0], 1e-5, 1e-5));
}

TEST(BatchedMatmulTest, DoublesAndSecondDerivativesGoThroughTorchMatmul) {
  torch::manual_seed(5);
  torch::Tensor a = torch::randn({2, 3, 4}, torch::kDouble);
  torch::Tensor b = torch::randn({2, 4, 5}, torch::kDouble);
  EXPECT_TRUE(torch::equal(BatchedMatmul(a, b), torch::matmul(a, b)));
  // d/da of sum((a b)^2) with create_graph, then differentiated again.
  torch::Tensor x = torch::randn({2, 3, 4}, torch::requires_grad());
  torch::Tensor y = torch::randn({2, 4, 5}, torch::requires_grad());
  auto second = [&](bool fast) {
    torch::Tensor c = fast ? BatchedMatmul(x, y) : torch::matmul(x, y);
    auto g = torch::autograd::grad({c.pow(2).sum()}, {x}, {},
                                   /*retain_graph=*/true,
                                   /*create_graph=*/true);
    return torch::autograd::grad({g[0].sum()}, {y})[0];
  };
  EXPECT_TRUE(torch::allclose(second(true), second(false), 1e-5, 1e-5));
}

TEST(BatchedMatmulTest, RejectsMismatchedShapes) {
  EXPECT_THROW(BatchedMatmul(torch::zeros({2, 3, 4}), torch::zeros({2, 5, 6})),
               c10::Error);
  EXPECT_THROW(BatchedMatmul(torch::zeros({2, 3, 4}), torch::zeros({3, 4, 6})),
               c10::Error);
  EXPECT_THROW(BatchedMatmul(torch::zeros({3, 4}), torch::zeros({4, 6})),
               c10::Error);
}

}  // namespace
}  // namespace gamatr::rl
