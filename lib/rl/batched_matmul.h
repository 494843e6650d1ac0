// BatchedMatmul: the product of two batches of small matrices,
//   a [B, n, k] x b [B, k, m] -> [B, n, m],
// with its gradients, for the critics' graph attention (alpha [B, S, S]
// times W h [B, S, d] with S = M + N nodes).
//
// LibTorch's CPU bmm (1.13, without MKL) evaluates such a batch as one
// dispatched GEMM call per batch row; here the whole batch is one loop,
// compiled for AVX-512F, AVX2 and the x86-64 baseline (env/simd.h) and
// picked at load time. The sums run in a fixed order, so a result depends
// only on the inputs and the CPU's clone; it differs from torch::matmul in
// the last bits (the test bounds it).
//
// Float32 CPU tensors only; anything else (other dtypes, devices, double
// backward with create_graph) goes through torch::matmul, which is exact to
// the same definition. Forward-mode AD is not supported: the critics are
// not differentiated in forward mode.
// Thread safety: a pure function of its inputs.
#ifndef GAMATR_RL_BATCHED_MATMUL_H_
#define GAMATR_RL_BATCHED_MATMUL_H_

#include <torch/torch.h>

namespace gamatr::rl {

// a: [B, n, k], b: [B, k, m] (any strides); returns a new [B, n, m] tensor.
torch::Tensor BatchedMatmul(const torch::Tensor& a, const torch::Tensor& b);

}  // namespace gamatr::rl

#endif  // GAMATR_RL_BATCHED_MATMUL_H_
