// GatAttention: the attention step of one graph attention layer, fused
// into one pass over the batch with a hand-written gradient:
//   e_ij  = LeakyReLU(a_src . wh_i + a_dst . wh_j, 0.2)  for neighbours j
//   alpha = softmax_j(e_i)                               (adj[i, j] true)
//   out_i = sum_j alpha_ij wh_j
// for the first `rows` nodes i of each graph. It is the same function as
// GatAttentionComposite (LibTorch ops, and the reference of the test), in
// about a third of the time at the critics' sizes (10-20 nodes): the
// composite's dozen elementwise ops on [B, S, S] and the per-row GEMM calls
// of LibTorch's bmm are one loop here. Sums run in a fixed order, so the
// result depends only on the inputs and the CPU's clone (env/simd.h); it
// differs from the composite in the last bits.
//
// Float32 CPU tensors; anything else, and double backward (create_graph),
// goes through the composite. Every row needs a neighbour (the critics'
// graphs have self-loops): a row without one gets alpha 0 and out 0, where
// the composite gives NaN. Forward-mode AD is not supported.
// Thread safety: pure functions of their inputs.
#ifndef GAMATR_RL_GAT_ATTENTION_H_
#define GAMATR_RL_GAT_ATTENTION_H_

#include <torch/torch.h>

namespace gamatr::rl {

struct GatAttentionResult {
  torch::Tensor out;    // [B, rows, d]
  torch::Tensor alpha;  // [B, rows, S], no gradient
};

// wh: [B, S, d]; a_src, a_dst: [d]; adj: [B, S', S] bool with S' >= rows;
// 0 <= rows <= S.
GatAttentionResult GatAttention(const torch::Tensor& wh,
                                const torch::Tensor& a_src,
                                const torch::Tensor& a_dst,
                                const torch::Tensor& adj, int64_t rows);
GatAttentionResult GatAttentionComposite(const torch::Tensor& wh,
                                         const torch::Tensor& a_src,
                                         const torch::Tensor& a_dst,
                                         const torch::Tensor& adj,
                                         int64_t rows);

}  // namespace gamatr::rl

#endif  // GAMATR_RL_GAT_ATTENTION_H_
