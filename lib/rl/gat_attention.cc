#include "rl/gat_attention.h"

#include <cmath>
#include <limits>
#include <vector>

#include "env/simd.h"

namespace gamatr::rl {
namespace {

constexpr float kSlope = 0.2f;  // LeakyReLU's negative slope

// x . y over n floats: eight partial sums in a fixed order, which the
// compiler widens without reassociating.
inline float Dot(const float* x, const float* y, int64_t n) {
  float acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int64_t q = 0;
  for (; q + 8 <= n; q += 8) {
    for (int l = 0; l < 8; ++l) acc[l] += x[q + l] * y[q + l];
  }
  float s = ((acc[0] + acc[4]) + (acc[1] + acc[5])) +
            ((acc[2] + acc[6]) + (acc[3] + acc[7]));
  for (; q < n; ++q) s += x[q] * y[q];
  return s;
}

// y += a x over n floats.
inline void Axpy(float a, const float* x, float* y, int64_t n) {
  for (int64_t q = 0; q < n; ++q) y[q] += a * x[q];
}

struct Dims {
  int64_t B, S, d, rows, adj_rows;  // adj: [B, adj_rows, S]
};

GAMATR_ENV_CLONES
void ForwardKernel(const Dims& k, const float* wh, const float* a_src,
                   const float* a_dst, const bool* adj, float* src, float* dst,
                   float* alpha, float* out) {
  const int64_t S = k.S, d = k.d, rows = k.rows;
  for (int64_t b = 0; b < k.B; ++b) {
    const float* w = wh + b * S * d;
    float* sb = src + b * rows;
    float* db = dst + b * S;
    for (int64_t j = 0; j < S; ++j) db[j] = Dot(a_dst, w + j * d, d);
    for (int64_t i = 0; i < rows; ++i) sb[i] = Dot(a_src, w + i * d, d);
    for (int64_t i = 0; i < rows; ++i) {
      const bool* nb = adj + (b * k.adj_rows + i) * S;
      float* al = alpha + (b * rows + i) * S;
      float top = -std::numeric_limits<float>::infinity();
      for (int64_t j = 0; j < S; ++j) {
        const float x = sb[i] + db[j];
        const float e = x > 0 ? x : kSlope * x;
        al[j] = e;
        if (nb[j] && e > top) top = e;
      }
      float z = 0;
      for (int64_t j = 0; j < S; ++j) {
        const float p = nb[j] ? std::exp(al[j] - top) : 0.0f;
        al[j] = p;
        z += p;
      }
      const float inv = z > 0 ? 1.0f / z : 0.0f;
      for (int64_t j = 0; j < S; ++j) al[j] *= inv;
      float* o = out + (b * rows + i) * d;
      for (int64_t q = 0; q < d; ++q) o[q] = 0.0f;
      for (int64_t j = 0; j < S; ++j) {
        if (al[j] != 0.0f) Axpy(al[j], w + j * d, o, d);
      }
    }
  }
}

// g_wh, g_asrc, g_adst (the outputs) start at zero; scratch holds 2 S
// floats.
GAMATR_ENV_CLONES
void BackwardKernel(const Dims& k, const float* wh, const float* a_src,
                    const float* a_dst, const bool* adj, const float* src,
                    const float* dst, const float* alpha, const float* g_out,
                    float* g_wh, float* g_asrc, float* g_adst, float* scratch) {
  const int64_t S = k.S, d = k.d, rows = k.rows;
  float* g_alpha = scratch;
  float* gdst = scratch + S;
  for (int64_t b = 0; b < k.B; ++b) {
    const float* w = wh + b * S * d;
    float* gw = g_wh + b * S * d;
    const float* sb = src + b * rows;
    const float* db = dst + b * S;
    for (int64_t j = 0; j < S; ++j) gdst[j] = 0.0f;
    for (int64_t i = 0; i < rows; ++i) {
      const bool* nb = adj + (b * k.adj_rows + i) * S;
      const float* al = alpha + (b * rows + i) * S;
      const float* g = g_out + (b * rows + i) * d;
      // out_i = sum_j alpha_ij wh_j: to alpha and to wh_j.
      float s = 0;
      for (int64_t j = 0; j < S; ++j) {
        if (al[j] == 0.0f) {
          g_alpha[j] = 0.0f;
          continue;
        }
        g_alpha[j] = Dot(g, w + j * d, d);
        s += al[j] * g_alpha[j];
        Axpy(al[j], g, gw + j * d, d);
      }
      // Softmax, then LeakyReLU, to the scores src_i + dst_j.
      float gs = 0;
      for (int64_t j = 0; j < S; ++j) {
        if (!nb[j]) continue;
        const float ge = al[j] * (g_alpha[j] - s);
        const float gx = sb[i] + db[j] > 0 ? ge : kSlope * ge;
        gs += gx;
        gdst[j] += gx;
      }
      Axpy(gs, a_src, gw + i * d, d);
      Axpy(gs, w + i * d, g_asrc, d);
    }
    for (int64_t j = 0; j < S; ++j) {
      Axpy(gdst[j], a_dst, gw + j * d, d);
      Axpy(gdst[j], w + j * d, g_adst, d);
    }
  }
}

class GatAttentionFn : public torch::autograd::Function<GatAttentionFn> {
 public:
  static torch::autograd::variable_list forward(
      torch::autograd::AutogradContext* ctx, const torch::Tensor& wh_in,
      const torch::Tensor& a_src_in, const torch::Tensor& a_dst_in,
      const torch::Tensor& adj_in, int64_t rows) {
    const torch::Tensor wh = wh_in.contiguous(), a_src = a_src_in.contiguous(),
                        a_dst = a_dst_in.contiguous(),
                        adj = adj_in.contiguous();
    const Dims k{wh.size(0), wh.size(1), wh.size(2), rows, adj.size(1)};
    const auto opt = wh.options();
    torch::Tensor src = torch::empty({k.B, rows}, opt);
    torch::Tensor dst = torch::empty({k.B, k.S}, opt);
    torch::Tensor alpha = torch::empty({k.B, rows, k.S}, opt);
    torch::Tensor out = torch::empty({k.B, rows, k.d}, opt);
    ForwardKernel(k, wh.data_ptr<float>(), a_src.data_ptr<float>(),
                  a_dst.data_ptr<float>(), adj.data_ptr<bool>(),
                  src.data_ptr<float>(), dst.data_ptr<float>(),
                  alpha.data_ptr<float>(), out.data_ptr<float>());
    ctx->save_for_backward({wh_in, a_src_in, a_dst_in});
    ctx->saved_data["adj"] = adj;
    ctx->saved_data["src"] = src;
    ctx->saved_data["dst"] = dst;
    ctx->saved_data["alpha"] = alpha;
    ctx->saved_data["rows"] = rows;
    ctx->mark_non_differentiable({alpha});
    return {out, alpha};
  }

  static torch::autograd::variable_list backward(
      torch::autograd::AutogradContext* ctx,
      torch::autograd::variable_list grad_out) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor adj = ctx->saved_data["adj"].toTensor();
    const int64_t rows = ctx->saved_data["rows"].toInt();
    torch::Tensor g = grad_out[0];
    if (!g.defined()) {
      g = torch::zeros({saved[0].size(0), rows, saved[0].size(2)},
                       saved[0].options());
    }
    if (torch::GradMode::is_enabled()) {
      // create_graph: differentiate the composite, whose graph is
      // differentiable again.
      const torch::Tensor out =
          GatAttentionComposite(saved[0], saved[1], saved[2], adj, rows).out;
      auto grads = torch::autograd::grad(
          {out}, {saved[0], saved[1], saved[2]}, {g}, /*retain_graph=*/true,
          /*create_graph=*/true, /*allow_unused=*/true);
      return {grads[0], grads[1], grads[2], torch::Tensor(), torch::Tensor()};
    }
    const torch::Tensor wh = saved[0].contiguous(),
                        a_src = saved[1].contiguous(),
                        a_dst = saved[2].contiguous();
    const torch::Tensor src = ctx->saved_data["src"].toTensor(),
                        dst = ctx->saved_data["dst"].toTensor(),
                        alpha = ctx->saved_data["alpha"].toTensor();
    g = g.contiguous();
    const Dims k{wh.size(0), wh.size(1), wh.size(2), rows, adj.size(1)};
    torch::Tensor g_wh = torch::zeros_like(wh);
    torch::Tensor g_asrc = torch::zeros_like(a_src);
    torch::Tensor g_adst = torch::zeros_like(a_dst);
    std::vector<float> scratch(static_cast<size_t>(2 * k.S));
    BackwardKernel(k, wh.data_ptr<float>(), a_src.data_ptr<float>(),
                   a_dst.data_ptr<float>(), adj.data_ptr<bool>(),
                   src.data_ptr<float>(), dst.data_ptr<float>(),
                   alpha.data_ptr<float>(), g.data_ptr<float>(),
                   g_wh.data_ptr<float>(), g_asrc.data_ptr<float>(),
                   g_adst.data_ptr<float>(), scratch.data());
    return {g_wh, g_asrc, g_adst, torch::Tensor(), torch::Tensor()};
  }
};

void CheckShapes(const torch::Tensor& wh, const torch::Tensor& a_src,
                 const torch::Tensor& a_dst, const torch::Tensor& adj,
                 int64_t rows) {
  TORCH_CHECK(wh.dim() == 3, "GatAttention: wh must be [B, S, d], got ",
              wh.sizes());
  const int64_t B = wh.size(0), S = wh.size(1), d = wh.size(2);
  TORCH_CHECK(a_src.dim() == 1 && a_src.size(0) == d && a_dst.dim() == 1 &&
                  a_dst.size(0) == d,
              "GatAttention: a_src and a_dst must be [", d, "]");
  TORCH_CHECK(adj.dim() == 3 && adj.size(0) == B && adj.size(2) == S &&
                  adj.size(1) >= rows && adj.scalar_type() == torch::kBool,
              "GatAttention: adj must be bool [", B, ", >= ", rows, ", ", S,
              "], got ", adj.sizes());
  TORCH_CHECK(rows >= 0 && rows <= S, "GatAttention: rows ", rows,
              " not in [0, ", S, "]");
}

}  // namespace

GatAttentionResult GatAttentionComposite(const torch::Tensor& wh,
                                         const torch::Tensor& a_src,
                                         const torch::Tensor& a_dst,
                                         const torch::Tensor& adj,
                                         int64_t rows) {
  CheckShapes(wh, a_src, a_dst, adj, rows);
  torch::Tensor src = torch::matmul(wh.narrow(1, 0, rows), a_src);  // [B, r]
  torch::Tensor dst = torch::matmul(wh, a_dst);                     // [B, S]
  torch::Tensor e =
      torch::leaky_relu(src.unsqueeze(2) + dst.unsqueeze(1), kSlope);
  e = e.masked_fill(adj.narrow(1, 0, rows).logical_not(),
                    -std::numeric_limits<float>::infinity());
  GatAttentionResult r;
  r.alpha = torch::softmax(e, 2);
  r.out = torch::matmul(r.alpha, wh);
  r.alpha = r.alpha.detach();
  return r;
}

GatAttentionResult GatAttention(const torch::Tensor& wh,
                                const torch::Tensor& a_src,
                                const torch::Tensor& a_dst,
                                const torch::Tensor& adj, int64_t rows) {
  CheckShapes(wh, a_src, a_dst, adj, rows);
  const bool fast = wh.scalar_type() == torch::kFloat &&
                    a_src.scalar_type() == torch::kFloat &&
                    a_dst.scalar_type() == torch::kFloat && wh.is_cpu() &&
                    a_src.is_cpu() && a_dst.is_cpu() && adj.is_cpu();
  if (!fast) return GatAttentionComposite(wh, a_src, a_dst, adj, rows);
  auto outs = GatAttentionFn::apply(wh, a_src, a_dst, adj, rows);
  return {outs[0], outs[1]};
}

}  // namespace gamatr::rl
