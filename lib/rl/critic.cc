#include "rl/critic.h"

#include <cmath>

#include "env/env.h"
#include "rl/actor.h"
#include "rl/gat_attention.h"

namespace gamatr::rl {

Status ParseCriticKind(const std::string& name, CriticKind* out) {
  if (name == "local")
    *out = CriticKind::kLocal;
  else if (name == "mlp")
    *out = CriticKind::kMlp;
  else if (name == "attention")
    *out = CriticKind::kAttention;
  else if (name == "gat")
    *out = CriticKind::kGat;
  else if (name == "ga")
    *out = CriticKind::kGa;
  else
    return Status::InvalidArgument("critic: unknown '" + name +
                                   "' (known: local, mlp, attention, gat, ga)");
  return Status::Ok();
}

const char* CriticKindName(CriticKind k) {
  switch (k) {
    case CriticKind::kLocal:
      return "local";
    case CriticKind::kMlp:
      return "mlp";
    case CriticKind::kAttention:
      return "attention";
    case CriticKind::kGat:
      return "gat";
    case CriticKind::kGa:
      return "ga";
  }
  return "?";
}

namespace {

torch::nn::Sequential Mlp(int64_t in, int64_t hidden, int64_t out_dim,
                          int layers) {
  torch::nn::Sequential s;
  s->push_back(torch::nn::LayerNorm(torch::nn::LayerNormOptions({in})));
  int64_t prev = in;
  for (int i = 0; i < layers; ++i) {
    int64_t width = i == layers - 1 ? out_dim : hidden;
    torch::nn::Linear lin(prev, width);
    InitLinear(lin, std::sqrt(2.0));
    s->push_back(lin);
    s->push_back(torch::nn::ReLU());
    s->push_back(torch::nn::LayerNorm(torch::nn::LayerNormOptions({width})));
    prev = width;
  }
  return s;
}

torch::nn::Linear OutLinear(int64_t in, int64_t out) {
  torch::nn::Linear lin(in, out);
  InitLinear(lin, 1.0);
  return lin;
}

}  // namespace

GatLayerImpl::GatLayerImpl(int64_t in, int64_t out) {
  w_ = register_module(
      "w", torch::nn::Linear(torch::nn::LinearOptions(in, out).bias(false)));
  torch::nn::init::xavier_uniform_(w_->weight, std::sqrt(2.0));
  a_src_ =
      register_parameter("a_src", torch::randn({out}) * (1.0 / std::sqrt(out)));
  a_dst_ =
      register_parameter("a_dst", torch::randn({out}) * (1.0 / std::sqrt(out)));
}

torch::Tensor GatLayerImpl::forward(const torch::Tensor& h,
                                    const torch::Tensor& adj, int64_t rows) {
  return Attend(w_(h), adj, rows);
}

torch::Tensor GatLayerImpl::Project(const torch::Tensor& h) { return w_(h); }

torch::Tensor GatLayerImpl::Attend(const torch::Tensor& wh,
                                   const torch::Tensor& adj, int64_t rows) {
  const int64_t S = wh.size(1);
  if (rows < 0 || rows > S) rows = S;
  GatAttentionResult r = GatAttention(wh, a_src_, a_dst_, adj, rows);
  alpha_ = r.alpha;  // [B, rows, S]
  return torch::elu(r.out);
}

SelfAttentionImpl::SelfAttentionImpl(int64_t d) {
  q = register_module("q", OutLinear(d, d));
  k = register_module("k", OutLinear(d, d));
  v = register_module("v", OutLinear(d, d));
}

torch::Tensor SelfAttentionImpl::forward(const torch::Tensor& x) {
  torch::Tensor qq = q(x), kk = k(x), vv = v(x);
  double scale = 1.0 / std::sqrt(static_cast<double>(qq.size(-1)));
  weights_ = torch::softmax(torch::matmul(qq, kk.transpose(1, 2)) * scale, 2);
  return torch::matmul(weights_, vv);
}

CriticImpl::CriticImpl(const CriticOptions& o)
    : options_(o),
      layout_(env::MakeObsLayout(o.num_agents, o.num_gus, o.obs_margin,
                                 o.obs_log_distance)) {
  const int64_t M = o.num_agents, N = o.num_gus, D = o.obs_dim;
  agent_ids_ = register_buffer("agent_ids", torch::eye(M));
  // The start-of-step fields of an observation: nothing an agent's action
  // at this step changes before Advance.
  const env::ObsLayout& l = layout_;
  keep_reduced_ = torch::zeros({D}, torch::kBool);
  keep_reduced_.narrow(0, l.own_pos, env::ObsLayout::kOwnDim).fill_(true);
  for (int n = 0; n < N; ++n) {
    const int g = l.gu_base + l.gu_stride * n;
    keep_reduced_[g + env::ObsLayout::kGuRelX] = true;
    keep_reduced_[g + env::ObsLayout::kGuRelY] = true;
    keep_reduced_[g + env::ObsLayout::kGuNearX] = true;
    keep_reduced_[g + env::ObsLayout::kGuNearY] = true;
    keep_reduced_[g + env::ObsLayout::kGuMine] = true;  // the last pairing
    // The margin: from the order and the last broadcasts.
    if (l.has_margin()) keep_reduced_[g + env::ObsLayout::kGuMargin] = true;
    // The log-distance: from the positions at the start of the step.
    if (l.gu_log_distance >= 0) keep_reduced_[g + l.gu_log_distance] = true;
  }
  keep_reduced_[l.time] = true;
  keep_reduced_[l.order] = true;
  num_views_ = o.kind == CriticKind::kLocal ? 1 : M;
  const int64_t V = D + 1;  // a view's row: observation and full flag
  switch (o.kind) {
    case CriticKind::kLocal: {
      local_ = register_module("local", torch::nn::ModuleList());
      local_head_ = register_module("local_head", torch::nn::ModuleList());
      for (int64_t m = 0; m < M; ++m) {
        local_->push_back(Mlp(D, o.hidden, o.hidden, 2));
        local_head_->push_back(OutLinear(o.hidden, 1));
      }
      state_dim_ = o.hidden;
      num_nodes_ = M;
      break;
    }
    case CriticKind::kMlp:
      mlp_ = register_module("mlp", Mlp(M * V, o.hidden, o.hidden, 2));
      mlp_head_ = register_module("mlp_head", OutLinear(o.hidden, M));
      state_dim_ = o.hidden;
      num_nodes_ = 1;
      break;
    case CriticKind::kAttention:
    case CriticKind::kGat:
    case CriticKind::kGa: {
      uav_enc_ = register_module("uav_enc", Mlp(V + M, o.hidden, o.embed, 2));
      state_dim_ = o.embed;
      num_nodes_ = M;
      if (o.kind != CriticKind::kAttention) {
        gu_enc_ = register_module("gu_enc", Mlp(3, o.embed, o.embed, 1));
        gat1_ = register_module("gat1", GatLayer(o.embed, o.embed));
        gat2_ = register_module("gat2", GatLayer(o.embed, o.embed));
        num_nodes_ = M + N;
      }
      int64_t head_in = o.embed + M;
      if (o.kind != CriticKind::kGat) {
        attn_ = register_module("attn", SelfAttention(o.embed));
        head_in += o.embed;
      }
      torch::nn::Sequential head;
      torch::nn::Linear l1(head_in, o.hidden);
      InitLinear(l1, std::sqrt(2.0));
      head->push_back(l1);
      head->push_back(torch::nn::ReLU());
      head->push_back(OutLinear(o.hidden, 1));
      head_ = register_module("head", head);
      break;
    }
  }
  if (o.gru)
    gru_ = register_module("gru", torch::nn::GRUCell(state_dim_, state_dim_));
}

torch::Tensor CriticImpl::Adjacency(const torch::Tensor& obs) const {
  const int64_t B = obs.size(0), M = options_.num_agents, N = options_.num_gus;
  const env::ObsLayout& l = layout_;
  torch::Tensor adj = torch::zeros({B, M + N, M + N}, torch::kBool);
  adj.narrow(1, 0, M).narrow(2, 0, M).fill_(true);  // UAV-UAV, incl. self
  // mine[b, m, n]: agent m paired GU n at the last step.
  torch::Tensor mine = obs.narrow(2, l.gu_base, l.gu_stride * N)
                           .reshape({B, M, N, l.gu_stride})
                           .select(3, env::ObsLayout::kGuMine) > 0.5;
  adj.narrow(1, 0, M).narrow(2, M, N).copy_(mine);
  adj.narrow(1, M, N).narrow(2, 0, M).copy_(mine.transpose(1, 2));
  torch::Tensor eye =
      torch::eye(N, torch::kBool).unsqueeze(0).expand({B, N, N});
  adj.narrow(1, M, N).narrow(2, M, N).copy_(eye);
  return adj;
}

torch::Tensor CriticImpl::FullRows(const torch::Tensor& obs) const {
  const int64_t M = options_.num_agents;
  const env::ObsLayout& l = layout_;
  // Order positions, exact: the field holds pos / max(1, M - 1).
  torch::Tensor pos = (obs.select(2, l.order) * std::max<int64_t>(1, M - 1))
                          .round()
                          .to(torch::kLong);    // [B, M]
  return pos.unsqueeze(1) <= pos.unsqueeze(2);  // [B, M (view), M (row)]
}

torch::Tensor CriticImpl::Reduced(const torch::Tensor& obs) const {
  return torch::where(keep_reduced_, obs, torch::zeros({}, obs.options()));
}

torch::Tensor CriticImpl::HeadViews(const torch::Tensor& obs) const {
  const int64_t B = obs.size(0), M = options_.num_agents, D = obs.size(2);
  const torch::Tensor full = FullRows(obs);  // [B, M, M]
  torch::Tensor rows =
      torch::where(full.unsqueeze(3), obs.unsqueeze(1).expand({B, M, M, D}),
                   Reduced(obs).unsqueeze(1).expand({B, M, M, D}));
  return torch::cat({rows, full.to(obs.scalar_type()).unsqueeze(3)}, 3);
}

torch::Tensor CriticImpl::Encode(const torch::Tensor& obs) {
  const int64_t B = obs.size(0), M = options_.num_agents, N = options_.num_gus,
                V = num_views_;
  switch (options_.kind) {
    case CriticKind::kLocal: {
      std::vector<torch::Tensor> xs;
      for (int64_t m = 0; m < M; ++m) {
        xs.push_back(local_[m]->as<torch::nn::SequentialImpl>()->forward(
            obs.select(1, m)));
      }
      return torch::stack(xs, 1);  // [B, M, h]
    }
    case CriticKind::kMlp:
      // [B * V, 1, h]: each view's rows concatenated.
      return mlp_->forward(HeadViews(obs).reshape({B * V, -1})).unsqueeze(1);
    default:
      break;
  }
  // A row of a view is agent j's observation in full or reduced, with its
  // flag: two inputs per sample and agent, whichever the view. Both are
  // encoded once and each view picks its rows' (the encoders act row by
  // row, so this is the encoding of every view's rows).
  const torch::Tensor full = FullRows(obs).unsqueeze(3);  // [B, V, M, 1]
  const torch::Tensor variants = torch::stack(
      {torch::cat({obs, torch::ones({B, M, 1}, obs.options())}, 2),
       torch::cat({Reduced(obs), torch::zeros({B, M, 1}, obs.options())}, 2)},
      1);  // [B, 2, M, D + 1]
  const torch::Tensor ids = agent_ids_.expand({B, 2, M, M});
  const torch::Tensor u2 =
      uav_enc_->forward(torch::cat({variants, ids}, 3));  // [B, 2, M, d]
  auto pick = [&](const torch::Tensor& x2) {  // [B, 2, M, d] -> [B * V, M, d]
    return torch::where(full, x2.narrow(1, 0, 1), x2.narrow(1, 1, 1))
        .reshape({B * V, M, x2.size(3)});
  };
  const torch::Tensor u = pick(u2);
  if (options_.kind == CriticKind::kAttention) return u;
  // GU node features: absolute position (in units of the half-width) from
  // agent 0's row, and the step fraction. They are start-of-step fields,
  // the same in every view of a sample, so they are encoded once per sample
  // and shared by its views; so is the graph (the last step's pairings are
  // start-of-step fields too).
  const env::ObsLayout& l = layout_;
  const torch::Tensor o0 = obs.select(1, 0);
  const torch::Tensor rel =
      o0.narrow(1, l.gu_base, l.gu_stride * N).reshape({B, N, l.gu_stride});
  const torch::Tensor gx =
      o0.narrow(1, l.own_pos, 1) + 2 * rel.select(2, env::ObsLayout::kGuRelX);
  const torch::Tensor gy = o0.narrow(1, l.own_pos + 1, 1) +
                           2 * rel.select(2, env::ObsLayout::kGuRelY);
  const torch::Tensor t = o0.narrow(1, l.time, 1).expand({B, N});
  const torch::Tensor g =
      gu_enc_->forward(torch::stack({gx, gy, t}, 2));  // [B, N, d]
  auto per_view = [&](const torch::Tensor& x) {  // [B, ...] -> [B * V, ...]
    std::vector<int64_t> shape = x.sizes().vec();
    shape.insert(shape.begin() + 1, V);
    std::vector<int64_t> flat = x.sizes().vec();
    flat[0] = B * V;
    return x.unsqueeze(1).expand(shape).reshape(flat);
  };
  const torch::Tensor h = torch::cat({u, per_view(g)}, 1);  // [B * V, M+N, d]
  const torch::Tensor adj = per_view(Adjacency(obs));
  // Residual GAT layers: a node keeps its own features beside the
  // attention-weighted mix of its neighbours'. The first layer's
  // projection is linear and row-wise: taken of the two row inputs and of
  // the shared GU nodes, then picked and spread like them.
  const torch::Tensor wh =
      torch::cat({pick(gat1_->Project(u2)), per_view(gat1_->Project(g))}, 1);
  const torch::Tensor h1 = h + gat1_->Attend(wh, adj);
  if (gru_) return h1 + gat2_(h1, adj);  // [B * V, M + N, d]: all carried
  // Without a GRU only the UAV nodes reach the head: the second layer's GU
  // rows are never read, so it computes the UAV rows only.
  return h1.narrow(1, 0, M) + gat2_(h1, adj, M);  // [B * V, M, d]
}

torch::Tensor CriticImpl::Head(const torch::Tensor& states, int64_t views) {
  const int64_t B = states.size(0), M = options_.num_agents;
  switch (options_.kind) {
    case CriticKind::kLocal: {
      std::vector<torch::Tensor> vs;
      for (int64_t m = 0; m < M; ++m) {
        vs.push_back(local_head_[m]->as<torch::nn::LinearImpl>()->forward(
            states.select(1, m)));
      }
      return torch::cat(vs, 1);  // [B, M]
    }
    case CriticKind::kMlp: {
      torch::Tensor v = mlp_head_(states.select(1, 0));  // [B, M]
      // Head m's value comes from view m.
      if (views == 1) return v;
      return v.reshape({B / views, views, M}).diagonal(0, 1, 2);
    }
    default:
      break;
  }
  torch::Tensor u = states.narrow(1, 0, M);  // UAV nodes
  torch::Tensor ids = agent_ids_.unsqueeze(0).expand({B, M, M});
  std::vector<torch::Tensor> parts = {u, ids};
  if (options_.kind != CriticKind::kGat) parts.push_back(attn_(u));
  torch::Tensor x = torch::cat(parts, 2);  // [B, M, head_in]
  // Head m's value comes from node m of view m: the head runs on those
  // rows only.
  if (views > 1) {
    x = x.reshape({B / views, views, M, x.size(2)})
            .diagonal(0, 1, 2)
            .transpose(1, 2);  // [B / V, M, head_in]
  }
  return head_->forward(x).squeeze(2);
}

torch::Tensor CriticImpl::forward(const torch::Tensor& obs,
                                  const torch::Tensor& starts) {
  const int64_t T = obs.size(0), E = obs.size(1), M = obs.size(2),
                D = obs.size(3), V = num_views_;
  // Node states [T * E * V, S, d]: sample-major, then the view (value
  // head).
  torch::Tensor states = Encode(obs.reshape({T * E, M, D}));
  if (gru_) {
    const int64_t rows = E * V * num_nodes_;
    states = states.reshape({T, rows, state_dim_});
    torch::Tensor h = torch::zeros({rows, state_dim_}, states.options());
    torch::Tensor keep = starts.logical_not()
                             .to(states.scalar_type())
                             .unsqueeze(2)
                             .expand({T, E, V * num_nodes_})
                             .reshape({T, rows, 1});
    std::vector<torch::Tensor> outs;
    outs.reserve(T);
    for (int64_t t = 0; t < T; ++t) {
      h = gru_(states[t], h * keep[t]);
      outs.push_back(h);
    }
    states = torch::stack(outs, 0).reshape({T * E * V, num_nodes_, state_dim_});
  }
  return Head(states, V).reshape({T, E, M});
}

}  // namespace gamatr::rl
