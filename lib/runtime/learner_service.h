// LearnerService: the central learner of the distributed runtime.
//
// It places every sim that says Hello into a slot of a worker group (groups
// of M sims with the same K; a new group, or the vacant place of a broken
// one), publishes the run config and the slot table (ASSIGN, latched), the
// current policy weights (latched, per agent), and a START_ITERATION for
// all complete groups. It assembles each group's trajectory chunks of that
// start; when every started group has delivered or broken, it runs the
// learner core's update on the union, publishes the next weights and starts
// the next iteration. A sim whose liveliness is lost breaks its group: that
// group's partial data is discarded and counted, the others go on. Groups
// of the same K with vacancies are then merged (ReformGroups), so a sim
// that restarted before its predecessor's loss was noticed, and was placed
// in a group of its own, fills the broken group again. Chunks of
// another start or of a stale policy version are rejected and counted.
// With a checkpoint path it resumes from the checkpoint at start, writes one
// every `checkpoint_every` iterations and at shutdown. Each iteration's
// records (metrics, then the on_iteration callback) go out before its
// checkpoint, so a kill never loses a record: a resume redoes at most the
// iterations after the last checkpoint.
//
// Failover: every learner says Hello (msg::LearnerState). A standby
// (options.standby) follows the run without acting: it keeps the sims'
// heartbeats and the active learner's, and when the active one is gone
// (liveliness lost, or silent for learner_timeout_s) it claims the next
// epoch (runtime/epoch_file.h), resumes from the shared checkpoint and
// continues with the sims as they are (of several standbys the one standing
// by the longest goes first). A learner started without --standby
// first listens for probe_s: if another is active, or a standby follows
// one (a restarted learner beside a live standby that waits out the crashed
// one's lease), it stands by instead. An
// active learner that sees an active one of a greater (epoch, instance)
// stands down and stands by; so does one whose epoch file names another
// when it is about to write a checkpoint. Sims take control and weights
// only from the greatest learner they have seen (sim_worker.h), so at most
// one learner's weights are applied by any sim at any time.
// Thread safety: Run is called from one thread; `stop` may be set anywhere;
// active(), activations() and stand_downs() may be read from any thread.
#ifndef GAMATR_RUNTIME_LEARNER_SERVICE_H_
#define GAMATR_RUNTIME_LEARNER_SERVICE_H_

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "bus/dispatch.h"
#include "bus/metrics.h"
#include "bus/transport.h"
#include "rl/learner.h"
#include "runtime/assembly.h"
#include "runtime/metric_journal.h"
#include "runtime/run_config.h"
#include "runtime/weights.h"

namespace gamatr::runtime {

// The run config a learner with these train options sends its sims: each
// field from the option of its name (rl/options.h ActorShapeOf for the
// actor's shape).
msg::RunConfig FromTrainOptions(const RunSpec& run,
                                const rl::TrainOptions& train);

struct LearnerServiceOptions {
  RunSpec run;
  rl::TrainOptions train;
  int iterations = 10;  // stop after this many (total, incl. resumed)
  // Path; empty: no checkpoints. The metrics journal is <checkpoint>.metrics.
  std::string checkpoint;
  int checkpoint_every = 1;
  std::string dump_first_batch;  // write the first collected batch here
  std::string dump_batches;      // dir: every batch as batch-<iter>.bin
  double iteration_timeout_s =
      30;               // a started group silent this long is dropped
  int min_workers = 1;  // complete groups needed before the first start
  // A sim whose heartbeat (Hello, every 2 s) has not come for this long is
  // taken as gone, as when its liveliness is lost (the backstop for a
  // liveliness notification that does not arrive).
  double sim_timeout_s = 10;
  bool no_update = false;  // collect only (benchmarks): the policy stays fixed
  // On completion, wait up to this long for a monitor (possibly
  // restarting) to report in its Hello that it recorded the final
  // iteration; only if a metrics reader was ever matched. 0: exit at once.
  double metrics_drain_s = 0;
  // A checkpoint or metrics-journal write that fails (a full or read-only
  // disk). false: logged when the failures start and when they end,
  // counted (stats, metric write_failures), the last good checkpoint kept
  // (a write never replaces it with a partial one); training goes on and
  // the next checkpoint tries again. true: Run stops with the error. Either
  // way a final checkpoint that cannot be written is an error of Run that
  // names the last good one.
  bool stop_on_write_error = false;
  // Start as a standby (see the class comment); needs `checkpoint`, the
  // active learner's.
  bool standby = false;
  // A learner started active first listens this long for an active one
  // (Hellos are latched, so a live one is heard at once on one host).
  double probe_s = 1.0;
  // The backstop for a lost liveliness notification: an active learner
  // whose Hello has not come for this long is taken as gone. A standby that
  // has heard no active learner for this long since it started takes over.
  // Longer than the Hello period (bus::kHelloPeriodS), so a live learner
  // is never taken as silent between two Hellos.
  double learner_timeout_s = 6;
  // With run.recorders > 0: how long the learner waits when Run begins,
  // before it publishes anything, for that many recorder readers to match
  // each of its weights, control and metrics topics; a Timeout error of Run
  // ("recorders: ...") after it.
  double recorder_wait_s = 60;
  Status Validate() const;
};

struct LearnerServiceStats {
  int64_t iterations_done = 0;
  int64_t discarded_groups = 0;  // partial data thrown away (group broke)
  int64_t stale_segments = 0;    // chunks of an old policy version
  int64_t foreign_segments = 0;  // chunks of another start
  int64_t bad_segments = 0;      // chunks that did not fit their group
  int64_t restarts = 0;          // iterations started again (all groups broke)
  int64_t checkpoint_write_failures = 0;
  int64_t journal_write_failures = 0;
  int64_t activations = 0;  // times it became the active learner
  int64_t stand_downs = 0;  // times it stood down for a greater learner
  uint64_t epoch = 0;       // its epoch when last active
  // The iteration it resumed at when it last became active (-1: never).
  int64_t resumed_at = -1;
};

// One progress report per iteration.
struct IterationReport {
  int64_t iteration = 0;       // completed iterations
  int64_t version = 0;         // policy version now published
  int groups = 0;              // groups whose data went into the update
  int sims = 0;                // connected sims
  double samples_per_s = 0;    // UAV-steps per second of wall time
  double seconds = 0;          // wall time of the iteration
  double collect_seconds = 0;  // from the start to the last chunk
  int64_t env_steps = 0;       // T x envs of the batch
  std::vector<double> mean_episode_reward;  // per UAV
};

class LearnerService {
 public:
  LearnerService(const LearnerServiceOptions& options,
                 bus::Transport* transport);
  Status Run(const std::atomic<bool>& stop);
  const LearnerServiceStats& stats() const { return stats_; }
  // Called once per iteration, before its checkpoint; an error stops Run.
  void set_on_iteration(std::function<Status(const IterationReport&)> f) {
    on_iter_ = std::move(f);
  }
  const std::string& instance() const { return instance_; }
  // Whether it is the active learner now, and how often it became active
  // and stood down: readable from any thread while Run runs (stats() only
  // once Run has returned).
  bool active() const { return active_now_.load(); }
  int64_t activations() const { return activations_now_.load(); }
  int64_t stand_downs() const { return stand_downs_now_.load(); }

 private:
  enum class Role { kProbing, kStandby, kActive };
  struct PeerLearner {
    uint64_t epoch = 0;
    bool active = false;
    int64_t iteration = 0;
    double since = 0;      // when it began standing by (Hello start_time)
    uint64_t follows = 0;  // LearnerState.follows
    double last_seen = 0;  // MonotonicSeconds
  };
  // The standby's and the prober's turn of the loop: becomes active when
  // no other learner is (see the class comment).
  Status MaybeActivate();
  Status Activate();
  // The next epoch, above every one seen (the epoch file's without a
  // checkpoint path: the greatest seen + 1).
  Status ClaimEpoch();
  // Claims again and republishes weights and slots (reclaim_).
  Status Reclaim();
  // An active learner with a greater (epoch, instance), or "".
  std::string Superseder() const;
  // A learner of the run it hears that has stood by longer (an earlier
  // Hello start_time, ties by instance), so goes first; with
  // `following`, only one that follows an active learner; or "".
  std::string Senior(bool following) const;
  // Back to standby: the training state goes, the sims' heartbeats stay.
  // heard: the superseder is a learner it hears.
  Status StandDown(const std::string& why, bool heard);
  Status PublishHello();
  void OnLearnerHello(const std::string& key, const msg::Hello* h);

  struct SimInfo {
    int K = 0;
    int worker = -1;
    int agent = -1;
    bool confirmed = false;  // its Hello reports this learner's slot
    double last_seen = 0;    // MonotonicSeconds of its last Hello
    msg::SimSlot reported;   // the slot its last Hello reported
  };
  // Places a sim into a group: the slot its Hello reported (of an earlier
  // learner) if that is free, else a vacancy of its K, else a new group.
  void Place(const std::string& key, SimInfo* info);
  // Sims silent for options.sim_timeout_s, as if their liveliness was lost.
  void ExpireSilentSims();
  struct Group {
    int K = 0;
    std::vector<std::string> slots;  // instance per agent, "" if vacant
    // The last iteration whose window this group delivered with its current
    // members: its sims' worlds are where the next window begins. -1: none.
    int64_t synced_through = -1;
    bool formed = false;  // Ready when last looked at (NoteFormedGroups)
  };
  // Every slot of group `g` filled by a sim that has taken it.
  bool Ready(const Group& g) const;
  // Moves sims from the highest-numbered groups with vacancies into the
  // vacancies of the lowest-numbered ones of the same K (a sim keeps its
  // agent index where it can), and removes the groups left empty. A group
  // that is running an iteration is complete, so it is never touched; a
  // group whose members change begins its next window on fresh worlds.
  void ReformGroups();
  // Logs each group that has become Ready since the last call, with its
  // members ("learner: worker W formed: ...").
  void NoteFormedGroups();

  Status Init();
  // Waits, when Run begins, for opt_.run.recorders recorder readers on
  // the weights, control and metrics topics.
  Status WaitForRecorders();
  Status PublishAssign();
  Status PublishWeights();
  // hist: attach its counts (and its window mean as the value).
  Status PublishMetric(const std::string& name, double value,
                       std::map<std::string, std::string> labels = {},
                       bus::metrics::Histogram* hist = nullptr);
  Status MaybeStart();
  // Ends the iteration once every started group delivered or broke: the
  // update, the checkpoint, the next weights and the report.
  Status Finish();
  void DropSilentGroups();
  Status PublishReport(const IterationReport& r, const rl::UpdateStats& us);
  void OnHello(const std::string& key, const msg::Hello* h);
  void OnSegment(const msg::TrajectorySegment& s);
  Status SaveCheckpoint();
  // The checkpoint, if the epoch file still names this learner (else sets
  // fenced_ and writes nothing).
  Status WriteCheckpoint();
  // A failed write of `file` (metrics::kCheckpointFile or kJournalFile):
  // counted and logged, or returned (options.stop_on_write_error). `ok`
  // reports a write of it that succeeded (the end of a run of failures).
  Status OnWrite(const char* file, const Status& s);
  // One turn of the loop while active: stand down if superseded, else
  // slots, the iteration's end and the next start. *done once the run's
  // iterations are complete.
  Status ActiveTurn(bool* done);
  // The final checkpoint, the last Hello and the metrics drain.
  Status EndRun();
  // Waits for the metrics readers before exit (options.metrics_drain_s).
  Status DrainMetrics();

  LearnerServiceOptions opt_;
  bus::Transport* t_;
  // hello and trajectory while training; hello only while draining.
  bus::Dispatcher run_dispatch_, drain_dispatch_;
  std::string instance_;
  env::EnvParams params_;
  std::unique_ptr<rl::Learner> learner_;
  LearnerServiceStats stats_;
  bus::metrics::Histogram update_seconds_{bus::metrics::kUpdateSeconds};
  bus::metrics::Histogram latency_{bus::metrics::kTrajectoryLatencySeconds};
  std::function<Status(const IterationReport&)> on_iter_;

  std::map<std::string, SimInfo> sims_;
  Role role_ = Role::kProbing;
  std::atomic<bool> active_now_{false};  // role_ == kActive, for any thread
  std::atomic<int64_t> activations_now_{0}, stand_downs_now_{0};
  uint64_t epoch_ = 0;
  uint64_t max_epoch_seen_ = 0;  // on learners' and sims' Hellos
  std::map<std::string, PeerLearner> learners_;  // the others, this run's
  bool heard_active_ = false;  // an active learner was heard at some point
  double standby_since_ = 0;   // MonotonicSeconds
  double standby_wall_ = 0;    // the same, wall clock (its Hello's start_time)
  double gone_at_ = -1e9;      // MonotonicSeconds the active one went
  std::string finished_by_;    // a learner that reported the run complete
  bool finished_ = false;      // ... and has left since
  bool fenced_ = false;        // the epoch file names another learner
  bool reclaim_ = false;       // a sim follows a greater learner no one hears
  uint64_t hello_seq_ = 0;
  double last_hello_ = -1e9;
  std::map<int, Group> groups_;  // by worker id
  bool assign_dirty_ = true;

  bool running_ = false;
  bool started_once_ = false;
  bool metrics_reader_seen_ = false;  // a metrics reader matched at some point
  // The metrics journal beside the checkpoint, and whether what it held
  // at start has been published again.
  std::unique_ptr<MetricJournal> journal_;
  bool replayed_ = false;
  double started_ = 0;
  // Publishes again the journal's metrics no monitor has a receipt for,
  // once a receipt came or 2 s after start.
  Status MaybeReplay();
  int64_t monitor_recorded_ = -1;  // a monitor's receipt (its Hello)
  uint64_t start_id_ = 0;
  double start_time_ = 0;
  double last_progress_ = 0;
  std::map<int, std::unique_ptr<GroupAssembly>> active_;  // started groups
  std::set<int> broken_;
  bool dumped_ = false;
  int64_t last_checkpoint_ = -1;  // iteration of the last good checkpoint
  std::map<std::string, int64_t> failing_;  // file -> failures in a row
};

}  // namespace gamatr::runtime

#endif  // GAMATR_RUNTIME_LEARNER_SERVICE_H_
