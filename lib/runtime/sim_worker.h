// SimWorker: one UAV-BS agent of one rollout worker (SPEC section 4).
//
// It starts knowing only its transport: it announces itself (Hello), takes
// the slot (worker group, agent) and run config (msg::RunConfig) the learner
// assigns on the control topic, and for every START_ITERATION of its group runs
// the iteration's window (steps [first_step, first_step + num_steps) of one
// episode; the whole episode by default) in each of its K envs, continuing
// the worlds its last window left unless told to begin on fresh ones, in
// lockstep with the other M - 1 sims of the group:
// per step and pairing round it waits for the broadcasts of the agents
// before it, acts (rl::PolicyNet in Eigen, batched over the envs where it is at
// that position), broadcasts its pairings and position, and when all M are in
// advances its UAV and computes its reward. GU motion and all randomness are
// counter-based, so the group agrees on the world without a world process.
// It sends its trajectory in chunks tagged with the policy version, and
// per-episode metrics and env 0's trace when an episode ends. New weights
// are taken only at iteration starts. If a peer stops answering the window
// is abandoned (the learner discards the group's data and starts the group
// on fresh worlds) and the sim waits for the next start. An assignment that
// changes the slot while a window runs abandons the window and is taken
// when it has unwound (the envs and actor the window uses live until then).
// Thread safety: Run is called from one thread; `stop` may be set anywhere.
#ifndef GAMATR_RUNTIME_SIM_WORKER_H_
#define GAMATR_RUNTIME_SIM_WORKER_H_

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bus/dispatch.h"
#include "bus/metrics.h"
#include "bus/transport.h"
#include "env/env.h"
#include "gamatr.pb.h"
#include "rl/policy.h"
#include "runtime/inbox.h"
#include "runtime/protocol.h"
#include "runtime/run_config.h"
#include "runtime/weights.h"

namespace gamatr::runtime {

struct SimOptions {
  int num_envs = 16;  // K
  // Unique id; generated if empty. Over DDS the transport's readers carry
  // it as their endpoint name (bus::BusOptions::endpoint_name): the group
  // waits for its members' pairing readers by it.
  std::string instance;
  double peer_timeout_s = 15;  // a step waits this long for the group
  double hello_every_s = bus::kHelloPeriodS;  // heartbeat period
  int chunk_steps = 100;                      // trajectory chunk length
  // On stop, wait up to this long for the metrics readers (the monitor) to
  // acknowledge every metric published; only if one was ever matched.
  double metrics_drain_s = 5;
  Status Validate() const;
};

struct SimStats {
  int64_t episodes = 0;  // episodes completed
  int64_t windows = 0;   // iterations' windows completed
  int64_t aborted = 0;
  int64_t assignments = 0;  // slots taken (a re-assignment counts again)
  int64_t env_steps = 0;
  int64_t last_applied_version = -1;
  std::vector<int64_t> applied_versions;  // in order, one per episode run
  // The learner epoch of every window run, in order (non-decreasing: a sim
  // never acts on a learner older than one it has followed).
  std::vector<uint64_t> applied_epochs;
  // Control and weights samples of a learner older than the one followed.
  int64_t fenced = 0;
};

class SimWorker {
 public:
  SimWorker(const SimOptions& options, bus::Transport* transport);
  Status Run(const std::atomic<bool>& stop);
  const SimStats& stats() const { return stats_; }
  const std::string& instance() const { return opt_.instance; }

 private:
  // The handlers of the subscribed topics (dispatch_).
  Status OnControl(const msg::Control& c);
  Status OnWeights(msg::PolicyWeights* w);
  Status OnPairing(msg::PairingBroadcast* b);
  Status Configure(const msg::Control& assign);
  // Takes a deferred assignment once no window is in progress.
  Status TakePendingAssign();
  // The window of `start`: weights, placement, the group's readers, then
  // per step this agent's turns and the advance, in chunks.
  Status RunWindow(const msg::Control& start, const std::atomic<bool>& stop);
  Status ApplyStartWeights(const msg::Control& start);
  // The other members' pairing readers and, before the sim's first window
  // of a run with recorders (msg::RunConfig.recorders), that many recorder
  // readers on each topic it publishes; Pumps while it waits.
  Status WaitForGroup(const std::atomic<bool>& stop);
  // Receives and handles for up to `timeout` s; an error if the window in
  // progress was superseded.
  Status Pump(double timeout);
  // One Receive, its samples dispatched, their messages recycled.
  Status ReceiveAndDispatch(double timeout);
  // Waits until ready() holds, applying step t's broadcasts as they come.
  Status WaitUntil(int t, const std::function<bool()>& ready,
                   const std::atomic<bool>& stop);
  // Row `row` of the window: this agent's turns at each of its order
  // positions (shared step path rl::TakeTurn) and their broadcasts.
  Status TakeTurns(int row, const std::atomic<bool>& stop);
  Status Broadcast(int t, int k, const std::vector<int>& envs);
  // Waits for the whole group, advances every env and records the rewards.
  Status AdvanceStep(int row, const std::atomic<bool>& stop);
  void RecordTrace(bool first_step, bool last_step);
  // The window's rows one after another: TakeTurns, AdvanceStep, flushes.
  Status RunRows(const std::atomic<bool>& stop);
  // The window's rows under the fixed order, where every env has this agent
  // at the same position, so a turn's groups are the same at every step:
  // each group goes through its rows on its own (its turn, then its advance
  // once the later agents' pairings are in), so this sim takes its turn of
  // step t + 1 on one group while the later agents still act on another of
  // step t. No group passes the end of the chunk before the chunk is
  // flushed. Per group the order of the calls is that of RunRows, and envs
  // are independent, so both give the same bits.
  Status RunRowsPipelined(const std::atomic<bool>& stop);
  // Records env e's step results at window row `row` after its Advance.
  void RecordStep(int row, int e);
  // Publishes the chunk's rows up to window row `row_end`.
  Status FlushChunk(int row_end, bool final);
  std::string Key() const;  // the sample key of this sim's slot
  // Places the envs where the window of `start` begins and sets win_.
  Status BeginWindow(const msg::Control& start);
  // Zeroes the episode accumulators and env 0's trace.
  void BeginEpisode(const msg::Control& start, bool from_step_zero);
  // Per-episode metrics of every env and env 0's trace.
  Status PublishEpisode(const msg::Control& start);
  // One metric of this sim (of env e, or of the sim if e < 0).
  // hist: attach its counts (and its window mean as the value).
  Status PublishMetric(const msg::Control& start, const std::string& name,
                       double value, int e,
                       bus::metrics::Histogram* hist = nullptr);
  Status PublishHello();
  // rejected_messages per topic and reason, those that changed since last.
  Status PublishRejected(const msg::Control& start);
  // Applies the buffered broadcasts of step t that are due, in order.
  void ApplyDue(int t);

  SimOptions opt_;
  bus::Transport* t_;
  SimStats stats_;
  uint64_t hello_seq_ = 0;
  bool metrics_reader_seen_ = false;
  std::string recorders_run_;  // the run whose recorders have matched
  std::map<std::string, uint64_t> rejected_sent_;  // "topic/reason" -> n
  bus::metrics::Histogram step_seconds_{bus::metrics::kStepSeconds};
  double last_hello_ = 0;

  // The greatest learner (runtime/protocol.h LearnerAfter) seen on control
  // or weights: the only one whose samples are taken.
  uint64_t fence_epoch_ = 0;
  std::string fence_learner_;
  // False (and counted) for a sample of an older learner; a newer one
  // moves the fence and drops the weights of the old.
  bool Admit(uint64_t epoch, const std::string& learner);

  // Assignment and run config.
  bool assigned_ = false;
  std::string learner_;
  uint64_t epoch_ = 0;  // learner_'s epoch
  uint32_t worker_ = 0, agent_ = 0;
  std::vector<std::string> members_;  // the group's instances (its ASSIGN)
  bus::Dispatcher dispatch_;          // control, weights, pairing
  msg::RunConfig cfg_;
  env::EnvParams params_;
  std::unique_ptr<env::BatchEnv> env_;
  rl::PolicyNet net_;  // the acting policy of this slot's agent
  // An assignment that came while a window ran (taken when it has unwound).
  bool assign_pending_ = false;
  msg::Control pending_assign_;
  // The pending assignment's learner's latest START for the pending slot.
  bool start_pending_ = false;
  msg::Control pending_start_;

  // The episode in progress, across windows.
  bool worlds_valid_ = false;   // envs are where the last window left them
  bool episode_whole_ = false;  // it began at step 0 in this sim
  std::vector<double> ep_reward_, ep_rate_, ep_std_, ep_served_;  // per env
  msg::EpisodeTrace trace_;                                       // env 0

  // Latest weights of the followed learner by agent and version (any
  // agent: the slot may change).
  std::map<uint32_t, std::map<int64_t, msg::PolicyWeights>> weights_;
  const msg::PolicyWeights* WeightsFor(int64_t version) const;
  bool have_start_ = false;
  msg::Control start_;
  uint64_t done_start_ = 0;  // start_id of the last episode run

  uint64_t cur_start_ = 0;  // start id of the window in progress
  BroadcastInbox inbox_;
  // Received samples, reused from one receive to the next (Recycle).
  std::vector<bus::Incoming> in_;

  // The window in progress and its buffers.
  struct Window {
    msg::Control start;
    int first = 0;  // the episode step of row 0
    int T = 0;      // rows
    bool ends_episode = false;
    int chunk_begin = 0;  // window row of the chunk's row 0
  } win_;
  rl::RolloutBatch chunk_;  // chunk_steps x K of this agent (M = 1)
  std::vector<env::AgentAction> actions_;  // per env
  std::vector<int> envs_, group_;          // envs of a turn, one group
  std::vector<uint8_t> pairing_;           // N, a received broadcast's GUs
  msg::PairingBroadcast bcast_;            // reused: Clear keeps capacity
  rl::EnvActs turn_;
};

}  // namespace gamatr::runtime

#endif  // GAMATR_RUNTIME_SIM_WORKER_H_
