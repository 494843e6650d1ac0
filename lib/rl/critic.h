// Critics of SPEC section 3. Every critic maps the observations of all M
// agents at each step to one value per agent (agents have their own rewards):
//   forward(obs [T, E, M, D], starts [T, E]) -> values [T, E, M].
//
// kinds:
//   local      IPPO: a separate MLP per agent on its own observation
//   mlp        centralised: MLP on the concatenation of all observations
//   attention  per-agent encoder, scaled dot-product attention over agents
//              softmax(q k^T / sqrt(d_k)) v, then a value head
//   gat        graph attention over the UAV-GU graph (a node per UAV and per
//              GU; an edge per UAV-GU pairing of the last step and between
//              every pair of UAVs; self-loops), two GAT layers
//              e_ij = LeakyReLU(a^T [W h_i || W h_j]), softmax over the
//              neighbours of i, each layer with a residual connection
//              (h + GAT(h)); value head on the UAV nodes
//   ga         gat, then attention over the UAV nodes, then the value head
// With `gru`, a GRU cell carries the node states (the hidden state for
// local / mlp) across steps: the state starts at zero at t = 0 and wherever
// starts[t, e] is set. Without it the time axis is just a batch axis.
//
// The value of agent m is a baseline for m's action, so it sees only what
// exists before that action. Observations are taken at each agent's turn:
// an agent later in the step's order observes m's current pairing (free
// flags, m's fresh broadcast). The centralised critics therefore compute
// value head m on its own view of the joint observation: the rows of m and
// of the agents before it in full, the rows of the agents after it reduced
// to their start-of-step fields (own position, GU positions, last-step
// pairing, time, order position; free flags and the other-agent blocks are
// zeroed; all of those are also in m's own row), and one flag per row
// (1 full, 0 reduced). Order positions come from each observation's order
// field. The GRU state of view m is fed only view m. `local` needs no view:
// head m reads row m only.
// Thread safety: as any torch module.
#ifndef GAMATR_RL_CRITIC_H_
#define GAMATR_RL_CRITIC_H_

#include <torch/torch.h>

#include <string>

#include "common/status.h"
#include "env/env.h"

namespace gamatr::rl {

enum class CriticKind { kLocal, kMlp, kAttention, kGat, kGa };
Status ParseCriticKind(const std::string& name, CriticKind* out);
const char* CriticKindName(CriticKind k);

struct CriticOptions {
  CriticKind kind = CriticKind::kMlp;
  int num_agents = 0;             // M
  int num_gus = 0;                // N
  int obs_dim = 0;                // D
  bool obs_margin = false;        // the GU blocks hold the margin field
  bool obs_log_distance = false;  // ... and the log-distance field
  int64_t hidden = 128;           // MLP width
  int64_t embed = 64;             // node / attention width
  bool gru = false;
};

// One graph attention layer with a single head.
class GatLayerImpl : public torch::nn::Module {
 public:
  GatLayerImpl(int64_t in, int64_t out);
  // h: [B, S, in]; adj: [B, S, S] bool (true where j is a neighbour of i).
  // Returns ELU(sum_j alpha_ij W h_j) for the first `rows` nodes i (all S
  // if rows < 0): [B, rows, out], and stores alpha [B, rows, S] in
  // last_alpha(). A node's output depends on the other nodes only as
  // neighbours, so rows = r gives the first r rows of the full output.
  torch::Tensor forward(const torch::Tensor& h, const torch::Tensor& adj,
                        int64_t rows = -1);
  // forward() in two parts: the projection W h (row by row, any leading
  // dimensions), and the attention on a projected [B, S, out].
  torch::Tensor Project(const torch::Tensor& h);
  torch::Tensor Attend(const torch::Tensor& wh, const torch::Tensor& adj,
                       int64_t rows = -1);
  const torch::Tensor& last_alpha() const { return alpha_; }

 private:
  torch::nn::Linear w_{nullptr};
  torch::Tensor a_src_, a_dst_;  // [out] each
  torch::Tensor alpha_;
};
TORCH_MODULE(GatLayer);

// Scaled dot-product self-attention over the S rows of x: [B, S, d].
class SelfAttentionImpl : public torch::nn::Module {
 public:
  explicit SelfAttentionImpl(int64_t d);
  torch::Tensor forward(const torch::Tensor& x);
  const torch::Tensor& last_weights() const { return weights_; }
  torch::nn::Linear q{nullptr}, k{nullptr}, v{nullptr};

 private:
  torch::Tensor weights_;
};
TORCH_MODULE(SelfAttention);

class CriticImpl : public torch::nn::Module {
 public:
  explicit CriticImpl(const CriticOptions& options);
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& starts);
  const CriticOptions& options() const { return options_; }

  // The graph of a batch of joint observations [B, M, D]: node features
  // are not returned; adjacency [B, M + N, M + N] bool (UAVs first).
  torch::Tensor Adjacency(const torch::Tensor& obs) const;
  // The per-head views of a batch of joint observations [B, M, D]:
  // [B, M (head), M (row), D + 1], the last feature being the full flag.
  torch::Tensor HeadViews(const torch::Tensor& obs) const;
  // Number of views the centralised kinds evaluate per sample: M, or 1 for
  // local.
  GatLayer gat_layer(int i) const { return i == 0 ? gat1_ : gat2_; }

 private:
  // Node states [B * V, S, d] of a batch of joint observations [B, M, D],
  // view-major within a sample (V = num_views_). gat / ga without a GRU
  // return the UAV nodes only (S = M), the rows the head reads.
  torch::Tensor Encode(const torch::Tensor& obs);
  // The full rows of each head's view: [B, M (head), M (row)] bool.
  torch::Tensor FullRows(const torch::Tensor& obs) const;
  // The observations reduced to their start-of-step fields.
  torch::Tensor Reduced(const torch::Tensor& obs) const;
  // Values [B / views, M] from (possibly recurrent) node states, head m's
  // from view m.
  torch::Tensor Head(const torch::Tensor& states, int64_t views);

  CriticOptions options_;
  env::ObsLayout layout_;  // of options_' M, N and fields, built once
  int64_t state_dim_ = 0;
  int64_t num_nodes_ = 0;       // S: rows of the recurrent state
  int64_t num_views_ = 1;       // views per sample
  torch::Tensor keep_reduced_;  // [D] bool: fields a reduced row keeps
  torch::nn::ModuleList local_{nullptr};  // kLocal: per agent encoders
  torch::nn::ModuleList local_head_{nullptr};
  torch::nn::Sequential mlp_{nullptr};  // kMlp encoder
  torch::nn::Linear mlp_head_{nullptr};
  torch::nn::Sequential uav_enc_{nullptr};  // attention / gat / ga
  torch::nn::Sequential gu_enc_{nullptr};   // gat / ga
  GatLayer gat1_{nullptr}, gat2_{nullptr};
  SelfAttention attn_{nullptr};
  torch::nn::Sequential head_{nullptr};
  torch::nn::GRUCell gru_{nullptr};
  torch::Tensor agent_ids_;  // [M, M] identity, a buffer
};
TORCH_MODULE(Critic);

}  // namespace gamatr::rl

#endif  // GAMATR_RL_CRITIC_H_
