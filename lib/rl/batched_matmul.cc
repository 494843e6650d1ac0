#include "rl/batched_matmul.h"

#include "env/simd.h"

namespace gamatr::rl {
namespace {

// c[b] = a[b] (n x k) * bm[b] (k x m), all row-major and contiguous.
GAMATR_ENV_CLONES
void ProductKernel(const float* a, const float* bm, float* c, int64_t B,
                   int64_t n, int64_t k, int64_t m) {
  for (int64_t s = 0; s < B; ++s) {
    const float* as = a + s * n * k;
    const float* bs = bm + s * k * m;
    float* cs = c + s * n * m;
    for (int64_t i = 0; i < n; ++i) {
      float* ci = cs + i * m;
      for (int64_t q = 0; q < m; ++q) ci[q] = 0.f;
      for (int64_t p = 0; p < k; ++p) {
        const float x = as[i * k + p];
        const float* bp = bs + p * m;
        for (int64_t q = 0; q < m; ++q) ci[q] += x * bp[q];
      }
    }
  }
}

// ga[b] = g[b] bm[b]^T (n x k) and gb[b] = a[b]^T g[b] (k x m); either
// output may be null (not needed).
GAMATR_ENV_CLONES
void GradientKernel(const float* a, const float* bm, const float* g, float* ga,
                    float* gb, int64_t B, int64_t n, int64_t k, int64_t m) {
  for (int64_t s = 0; s < B; ++s) {
    const float* as = a + s * n * k;
    const float* bs = bm + s * k * m;
    const float* gs = g + s * n * m;
    if (ga) {
      float* gas = ga + s * n * k;
      for (int64_t i = 0; i < n; ++i) {
        const float* gi = gs + i * m;
        for (int64_t p = 0; p < k; ++p) {
          const float* bp = bs + p * m;
          // Eight partial sums in a fixed order: a dot product the
          // compiler can widen without reassociating.
          float acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
          int64_t q = 0;
          for (; q + 8 <= m; q += 8) {
            for (int l = 0; l < 8; ++l) acc[l] += gi[q + l] * bp[q + l];
          }
          float sum = ((acc[0] + acc[4]) + (acc[1] + acc[5])) +
                      ((acc[2] + acc[6]) + (acc[3] + acc[7]));
          for (; q < m; ++q) sum += gi[q] * bp[q];
          gas[i * k + p] = sum;
        }
      }
    }
    if (gb) {
      float* gbs = gb + s * k * m;
      for (int64_t p = 0; p < k; ++p) {
        float* gp = gbs + p * m;
        for (int64_t q = 0; q < m; ++q) gp[q] = 0.f;
        for (int64_t i = 0; i < n; ++i) {
          const float x = as[i * k + p];
          const float* gi = gs + i * m;
          for (int64_t q = 0; q < m; ++q) gp[q] += x * gi[q];
        }
      }
    }
  }
}

class BatchedMatmulFn : public torch::autograd::Function<BatchedMatmulFn> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx,
                               const torch::Tensor& a_in,
                               const torch::Tensor& b_in) {
    const torch::Tensor a = a_in.contiguous(), b = b_in.contiguous();
    ctx->save_for_backward({a, b});
    torch::Tensor c =
        torch::empty({a.size(0), a.size(1), b.size(2)}, a.options());
    ProductKernel(a.data_ptr<float>(), b.data_ptr<float>(), c.data_ptr<float>(),
                  a.size(0), a.size(1), a.size(2), b.size(2));
    return c;
  }

  static torch::autograd::variable_list backward(
      torch::autograd::AutogradContext* ctx,
      torch::autograd::variable_list grad_out) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &a = saved[0], &b = saved[1];
    const bool need_a = ctx->needs_input_grad(0),
               need_b = ctx->needs_input_grad(1);
    if (torch::GradMode::is_enabled()) {
      // create_graph: the gradients must be differentiable themselves.
      const torch::Tensor& g = grad_out[0];
      return {need_a ? torch::matmul(g, b.transpose(1, 2)) : torch::Tensor(),
              need_b ? torch::matmul(a.transpose(1, 2), g) : torch::Tensor()};
    }
    const torch::Tensor g = grad_out[0].contiguous();
    torch::Tensor ga = need_a ? torch::empty_like(a) : torch::Tensor();
    torch::Tensor gb = need_b ? torch::empty_like(b) : torch::Tensor();
    GradientKernel(a.data_ptr<float>(), b.data_ptr<float>(),
                   g.data_ptr<float>(), need_a ? ga.data_ptr<float>() : nullptr,
                   need_b ? gb.data_ptr<float>() : nullptr, a.size(0),
                   a.size(1), a.size(2), b.size(2));
    return {ga, gb};
  }
};

}  // namespace

torch::Tensor BatchedMatmul(const torch::Tensor& a, const torch::Tensor& b) {
  TORCH_CHECK(a.dim() == 3 && b.dim() == 3 && a.size(0) == b.size(0) &&
                  a.size(2) == b.size(1),
              "BatchedMatmul: need [B, n, k] x [B, k, m], got ", a.sizes(),
              " x ", b.sizes());
  const bool fast = a.scalar_type() == torch::kFloat &&
                    b.scalar_type() == torch::kFloat && a.is_cpu() &&
                    b.is_cpu();
  if (!fast) return torch::matmul(a, b);
  return BatchedMatmulFn::apply(a, b);
}

}  // namespace gamatr::rl
