// gamatr-experiment: the paper's experiment grid in one command.
//
//   run    scenarios x algorithms x seeds, in-process trainers (gamatr-train)
//          N at a time, plus the built-in policies as references
//          (gamatr-env rollout). Resumable: a rerun skips finished runs and
//          resumes a killed one from its checkpoint. One progress line with
//          an ETA covers the grid.
//   report the final reward per UAV and algorithm as mean +- 95 % CI over
//          seeds (Markdown and CSV), the built-in policies as reference rows.
//
// Layout of DIR: grid.txt (the grid; a rerun must name the same one),
// runs/<scenario>/<method>/s<seed>/ (train.csv, train.log, ckpt.pt, done;
// rollout.txt for the policies), report/.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/process.h"
#include "common/stats.h"
#include "config/config.h"
#include "env/params.h"

namespace fs = std::filesystem;
namespace genv = gamatr::env;
using gamatr::Status;

namespace {

using gamatr::tool::Check;
using gamatr::tool::Failure;

const std::vector<std::string> kAlgos = {
    "ippo", "matr", "hatrpo", "graph-matr", "attention-matr", "ga-matr"};
const std::vector<std::string> kPolicies = {"random", "nearest", "greedy",
                                            "greedy-search"};

std::vector<std::string> SplitComma(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, ',');)
    if (!x.empty()) out.push_back(x);
  return out;
}

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}

// "1-5" or "1,3,7".
std::vector<uint64_t> ParseSeeds(const std::string& s) {
  std::vector<uint64_t> out;
  for (const std::string& part : SplitComma(s)) {
    const auto dash = part.find('-');
    char* end = nullptr;
    if (dash == std::string::npos) {
      uint64_t v = std::strtoull(part.c_str(), &end, 10);
      if (*end) throw Failure{2, "--seeds: bad seed '" + part + "'"};
      out.push_back(v);
      continue;
    }
    uint64_t a = std::strtoull(part.substr(0, dash).c_str(), &end, 10);
    bool ok = *end == 0;
    uint64_t b = std::strtoull(part.substr(dash + 1).c_str(), &end, 10);
    ok = ok && *end == 0 && dash > 0 && a <= b && b - a < 1000;
    if (!ok) throw Failure{2, "--seeds: bad range '" + part + "'"};
    for (uint64_t v = a; v <= b; ++v) out.push_back(v);
  }
  if (out.empty()) throw Failure{2, "--seeds: no seed"};
  return out;
}

struct Grid {
  std::vector<std::string> scenarios, algos;
  std::vector<uint64_t> seeds;
  int episodes = 1000;
  int envs = 4;
  std::vector<std::string> sets;  // --set flags passed to every run

  std::string Text() const {
    std::ostringstream o;
    o << "scenarios=" << Join(scenarios) << "\nalgos=" << Join(algos)
      << "\nseeds=";
    for (size_t i = 0; i < seeds.size(); ++i) o << (i ? "," : "") << seeds[i];
    o << "\nepisodes=" << episodes << "\nenvs=" << envs << "\n";
    for (const auto& s : sets) o << "set=" << s << "\n";
    return o.str();
  }
  static Grid Parse(const std::string& text, const std::string& where) {
    Grid g;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
      const auto eq = line.find('=');
      if (eq == std::string::npos) continue;
      const std::string k = line.substr(0, eq), v = line.substr(eq + 1);
      if (k == "scenarios")
        g.scenarios = SplitComma(v);
      else if (k == "algos")
        g.algos = SplitComma(v);
      else if (k == "seeds")
        g.seeds = ParseSeeds(v);
      else if (k == "episodes")
        g.episodes = std::atoi(v.c_str());
      else if (k == "envs")
        g.envs = std::atoi(v.c_str());
      else if (k == "set")
        g.sets.push_back(v);
      else
        throw Failure{2, where + ": unknown key '" + k + "'"};
    }
    if (g.scenarios.empty() || g.algos.empty())
      throw Failure{2, where + ": not a grid file"};
    return g;
  }
};

// The environment parameters and the iteration count of one scenario.
struct ScenarioPlan {
  genv::EnvParams params;
  int rollout_steps = 0;
  int64_t iterations = 0;
};

ScenarioPlan Plan(const Grid& g, const std::string& scenario) {
  gamatr::config::Config cfg;
  for (const auto& s : g.sets) Check(gamatr::config::ApplySetFlag(s, &cfg));
  ScenarioPlan p;
  Check(genv::MakeParams(scenario, cfg.sections["env"], &p.params)
            .WithContext("scenario " + scenario));
  const auto& train = cfg.sections["train"];
  if (train.count("envs"))
    throw Failure{2, "--set train.envs: use --envs (the grid records it)"};
  auto r = train.find("rollout_steps");
  p.rollout_steps = r == train.end() ? 0 : std::atoi(r->second.c_str());
  const int R = p.rollout_steps > 0 ? p.rollout_steps : p.params.T_max;
  if (R > p.params.T_max || p.params.T_max % R != 0) {
    throw Failure{2, "train.rollout_steps: must divide T_max (" +
                         std::to_string(p.params.T_max) + "), got " +
                         std::to_string(R)};
  }
  // episodes x T_max env-steps in all, envs x R per iteration.
  const int64_t steps = static_cast<int64_t>(g.episodes) * p.params.T_max;
  const int64_t per = static_cast<int64_t>(g.envs) * R;
  p.iterations = (steps + per - 1) / per;
  return p;
}

std::string RunDir(const std::string& out, const std::string& scenario,
                   const std::string& method, uint64_t seed) {
  return out + "/runs/" + scenario + "/" + method + "/s" + std::to_string(seed);
}

int64_t CsvRows(const std::string& path) {
  std::ifstream in(path);
  int64_t n = -1;  // the header
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) ++n;
  return n < 0 ? 0 : n;
}

struct Job {
  std::string dir;
  std::vector<std::string> argv;
  int64_t iterations = 0;  // 0: a policy rollout
  pid_t pid = -1;
};

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

pid_t Spawn(const Job& j) {
  // A trainer appends to its log across resumes; a rollout's output is its
  // result and starts over.
  const bool train = j.iterations > 0;
  const std::string log = j.dir + (train ? "/train.log" : "/rollout.txt");
  pid_t pid = fork();
  if (pid != 0) return pid;
  int fd = ::open(log.c_str(),
                  O_WRONLY | O_CREAT | (train ? O_APPEND : O_TRUNC), 0644);
  if (fd >= 0) {
    dup2(fd, 1);
    dup2(fd, 2);
    ::close(fd);
  }
  std::vector<char*> argv;
  for (const auto& a : j.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  execv(argv[0], argv.data());
  std::perror("gamatr-experiment: exec");
  _exit(127);
}

std::string Hms(double s) {
  if (!(s >= 0) || !std::isfinite(s)) return "--:--:--";
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02ld:%02ld:%02ld", t / 3600, t / 60 % 60,
                t % 60);
  return buf;
}

int RunGrid(const Grid& g, const std::string& out, int jobs,
            const std::string& bin) {
  fs::create_directories(out);
  const std::string grid_path = out + "/grid.txt";
  if (fs::exists(grid_path)) {
    std::ifstream in(grid_path);
    std::stringstream ss;
    ss << in.rdbuf();
    if (ss.str() != g.Text()) {
      throw Failure{2, "--out: " + out +
                           " holds another grid (see grid.txt); name the "
                           "same grid to resume it, or another --out"};
    }
  } else {
    std::ofstream o(grid_path);
    o << g.Text();
    if (!o) throw Failure{1, grid_path + ": cannot write"};
  }
  std::vector<Job> todo;
  int64_t total_iters = 0, skipped = 0;
  for (const auto& scenario : g.scenarios) {
    const ScenarioPlan plan = Plan(g, scenario);
    for (const auto& policy : kPolicies) {
      for (uint64_t seed : g.seeds) {
        Job j;
        j.dir = RunDir(out, scenario, policy, seed);
        if (fs::exists(j.dir + "/done")) continue;
        fs::create_directories(j.dir);
        j.argv = {bin + "/gamatr-env",
                  "rollout",
                  "--scenario",
                  scenario,
                  "--policy",
                  policy,
                  "--episodes",
                  "20",
                  "--envs",
                  "4",
                  "--seed",
                  std::to_string(seed)};
        for (const auto& s : g.sets) {
          j.argv.push_back("--set");
          j.argv.push_back(s);
        }
        todo.push_back(j);
      }
    }
    for (const auto& algo : g.algos) {
      for (uint64_t seed : g.seeds) {
        Job j;
        j.dir = RunDir(out, scenario, algo, seed);
        j.iterations = plan.iterations;
        total_iters += plan.iterations;
        if (fs::exists(j.dir + "/done")) {
          ++skipped;
          continue;
        }
        fs::create_directories(j.dir);
        const std::string ckpt = j.dir + "/ckpt.pt";
        j.argv = {bin + "/gamatr-train",
                  "--scenario",
                  scenario,
                  "--algo",
                  algo,
                  "--seed",
                  std::to_string(seed),
                  "--envs",
                  std::to_string(g.envs),
                  "--iterations",
                  "1",
                  "--until",
                  std::to_string(plan.iterations),
                  "--csv",
                  j.dir + "/train.csv",
                  "--checkpoint",
                  ckpt,
                  "--checkpoint-every",
                  "1"};
        if (fs::exists(ckpt)) {
          j.argv.push_back("--resume");
          j.argv.push_back(ckpt);
        }
        for (const auto& s : g.sets) {
          j.argv.push_back("--set");
          j.argv.push_back(s);
        }
        todo.push_back(j);
      }
    }
  }
  auto done_iters = [&] {
    int64_t n = 0;
    for (const auto& scenario : g.scenarios) {
      const ScenarioPlan plan = Plan(g, scenario);
      for (const auto& algo : g.algos)
        for (uint64_t seed : g.seeds)
          n += std::min<int64_t>(
              plan.iterations,
              CsvRows(RunDir(out, scenario, algo, seed) + "/train.csv"));
    }
    return n;
  };
  const int64_t runs_total = static_cast<int64_t>(
      g.scenarios.size() * g.algos.size() * g.seeds.size());
  std::printf(
      "gamatr-experiment: %lld runs (%lld finished before), %zu jobs "
      "to do, %d at a time, out %s\n",
      static_cast<long long>(runs_total), static_cast<long long>(skipped),
      todo.size(), jobs, out.c_str());
  std::fflush(stdout);

  signal(SIGINT, OnSignal);
  signal(SIGTERM, OnSignal);
  const auto t0 = std::chrono::steady_clock::now();
  const int64_t iters0 = done_iters();
  size_t next = 0;
  std::vector<Job*> running;
  int failed = 0;
  int64_t finished = skipped;
  double last_print = -1e9;
  while ((next < todo.size() || !running.empty()) && !g_stop) {
    while (next < todo.size() && static_cast<int>(running.size()) < jobs) {
      Job& j = todo[next++];
      j.pid = Spawn(j);
      running.push_back(&j);
    }
    int status = 0;
    pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0) {
      for (size_t i = 0; i < running.size(); ++i) {
        Job& j = *running[i];
        if (j.pid != pid) continue;
        const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0 &&
                        (j.iterations == 0 ||
                         CsvRows(j.dir + "/train.csv") >= j.iterations);
        if (ok) {
          std::ofstream(j.dir + "/done") << "ok\n";
          if (j.iterations > 0) ++finished;
        } else {
          ++failed;
          std::fprintf(stderr, "gamatr-experiment: %s failed (see its log)\n",
                       j.dir.c_str());
        }
        running.erase(running.begin() + i);
        break;
      }
      continue;
    }
    const double el =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count();
    if (el - last_print >= 5 || (next == todo.size() && running.empty())) {
      last_print = el;
      const int64_t it = done_iters();
      const double f =
          total_iters > 0 ? static_cast<double>(it) / total_iters : 1.0;
      const double rate = (it - iters0) / std::max(el, 1e-9);
      const double eta = rate > 0 ? (total_iters - it) / rate : -1;
      std::printf(
          "grid: %lld/%lld runs done, %zu running, %.1f%% of "
          "iterations, elapsed %s, ETA %s\n",
          static_cast<long long>(finished), static_cast<long long>(runs_total),
          running.size(), 100 * f, Hms(el).c_str(), Hms(eta).c_str());
      std::fflush(stdout);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  if (g_stop) {
    for (Job* j : running) kill(j->pid, SIGTERM);
    for (Job* j : running) waitpid(j->pid, nullptr, 0);
    std::printf("gamatr-experiment: stopped; run it again to resume\n");
    return 130;
  }
  std::printf("gamatr-experiment: %lld/%lld runs done, %d failed\n",
              static_cast<long long>(finished),
              static_cast<long long>(runs_total), failed);
  return failed ? 1 : 0;
}

// ---- report -----------------------------------------------------------------

struct Final {
  std::vector<double> reward, gus;  // per UAV
};

// Mean over the last `last` rows of a learning curve.
bool FinalOfCsv(const std::string& path, int M, int last, Final* f) {
  std::ifstream in(path);
  std::string header;
  if (!std::getline(in, header)) return false;
  std::vector<std::string> cols;
  {
    std::stringstream ss(header);
    for (std::string c; std::getline(ss, c, ',');) cols.push_back(c);
  }
  std::vector<int> rc(M, -1), gc(M, -1);
  for (size_t i = 0; i < cols.size(); ++i) {
    for (int m = 0; m < M; ++m) {
      if (cols[i] == "reward_uav" + std::to_string(m + 1)) rc[m] = i;
      if (cols[i] == "gus_uav" + std::to_string(m + 1)) gc[m] = i;
    }
  }
  std::vector<std::vector<double>> rows;
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    std::vector<double> v;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');)
      v.push_back(std::atof(c.c_str()));
    rows.push_back(v);
  }
  if (rows.empty()) return false;
  const size_t from =
      rows.size() > static_cast<size_t>(last) ? rows.size() - last : 0;
  f->reward.assign(M, 0.0);
  f->gus.assign(M, 0.0);
  for (int m = 0; m < M; ++m) {
    if (rc[m] < 0 || gc[m] < 0) return false;
    for (size_t r = from; r < rows.size(); ++r) {
      f->reward[m] += rows[r][rc[m]];
      f->gus[m] += rows[r][gc[m]];
    }
    f->reward[m] /= rows.size() - from;
    f->gus[m] /= rows.size() - from;
  }
  return true;
}

// "uav k: mean_episode_reward X mean_rate_mbps Y mean_paired_gus G".
bool FinalOfRollout(const std::string& path, int M, Final* f) {
  std::ifstream in(path);
  f->reward.assign(M, 0.0);
  f->gus.assign(M, 0.0);
  int seen = 0;
  for (std::string line; std::getline(in, line);) {
    int k = 0;
    double r = 0, rate = 0, g = 0;
    if (std::sscanf(line.c_str(),
                    "uav %d: mean_episode_reward %lf mean_rate_mbps %lf "
                    "mean_paired_gus %lf",
                    &k, &r, &rate, &g) == 4 &&
        k >= 1 && k <= M) {
      f->reward[k - 1] = r;
      f->gus[k - 1] = g;
      ++seen;
    }
  }
  return seen == M;
}

// Column `name` of every row of a learning curve (empty if absent).
std::vector<double> CsvColumn(const std::string& path,
                              const std::string& name) {
  std::ifstream in(path);
  std::string header;
  std::vector<double> out;
  if (!std::getline(in, header)) return out;
  int col = -1, i = 0;
  std::stringstream hs(header);
  for (std::string c; std::getline(hs, c, ','); ++i)
    if (c == name) col = i;
  if (col < 0) return out;
  for (std::string line; std::getline(in, line);) {
    std::stringstream ss(line);
    std::string c;
    for (int k = 0; k <= col && std::getline(ss, c, ','); ++k) {
    }
    out.push_back(std::atof(c.c_str()));
  }
  return out;
}

// curves-<scenario>.png: per UAV, each algorithm's mean episode reward over
// seeds per iteration with its 95 % CI band, against episodes (the paper's
// Figs. 4, 7 and 10).
Status PlotCurves(const Grid& g, const std::string& out,
                  const std::string& scenario, const ScenarioPlan& plan) {
  const int M = plan.params.M;
  const int R = plan.rollout_steps > 0 ? plan.rollout_steps : plan.params.T_max;
  const double episodes_per_iter =
      static_cast<double>(g.envs) * R / plan.params.T_max;
  const std::string dat = out + "/report/.curves-" + scenario + ".dat";
  std::ofstream d(dat);
  std::vector<std::string> plots(M);
  int block = 0;
  for (int m = 0; m < M; ++m) {
    for (size_t a = 0; a < g.algos.size(); ++a) {
      const std::string& algo = g.algos[a];
      const std::string colour = std::to_string(a % 8 + 1);
      std::vector<std::vector<double>> seeds;
      size_t len = SIZE_MAX;
      for (uint64_t seed : g.seeds) {
        std::vector<double> v =
            CsvColumn(RunDir(out, scenario, algo, seed) + "/train.csv",
                      "reward_uav" + std::to_string(m + 1));
        if (v.empty()) continue;
        len = std::min(len, v.size());
        seeds.push_back(std::move(v));
      }
      if (seeds.empty()) continue;
      for (size_t i = 0; i < len; ++i) {
        std::vector<double> x;
        for (const auto& s : seeds) x.push_back(s[i]);
        const gamatr::MeanCi c = gamatr::MeanWithCi95(x);
        d << (i + 1) * episodes_per_iter << " " << c.mean << " "
          << c.mean - c.half_width << " " << c.mean + c.half_width << "\n";
      }
      d << "\n\n";
      const std::string idx = "'" + dat + "' index " + std::to_string(block);
      plots[m] += std::string(plots[m].empty() ? "" : ", ") + idx +
                  " using 1:3:4 with filledcurves fs transparent solid 0.2 "
                  "lc " +
                  colour + " notitle, " + idx +
                  " using 1:2 with lines lw 2 lc " + colour + " title '" +
                  algo + "'";
      ++block;
    }
  }
  d.close();
  if (plots[0].empty()) return Status::Ok();
  std::ostringstream gp;
  gp << "set terminal pngcairo size 1100," << 380 * M
     << " font ',11'\nset termoption noenhanced\nset output '" << out
     << "/report/curves-" << scenario << ".png'\nset multiplot layout " << M
     << ",1\nset grid\nset key top left box opaque\nset xlabel 'episode'\n"
     << "set ylabel 'episode reward'\n";
  for (int m = 0; m < M; ++m) {
    gp << "set title '" << scenario << ", UAV " << m + 1 << ": mean over "
       << g.seeds.size() << " seeds, 95 % CI'\nplot " << plots[m] << "\n";
  }
  gp << "unset multiplot\n";
  const std::string script = out + "/report/.curves.gp";
  std::ofstream(script) << gp.str();
  const std::string err = out + "/report/.gnuplot.err";
  const int rc =
      std::system(("gnuplot '" + script + "' 2>'" + err + "'").c_str());
  if (rc != 0) {
    std::ifstream e(err);
    std::stringstream ss;
    ss << e.rdbuf();
    return Status::Internal("gnuplot failed: " + ss.str());
  }
  fs::remove(script);
  fs::remove(err);
  fs::remove(dat);
  return Status::Ok();
}

std::string Cell(const gamatr::MeanCi& c, int decimals) {
  char buf[64];
  if (c.n < 2)
    std::snprintf(buf, sizeof buf, "%.*f", decimals, c.mean);
  else
    std::snprintf(buf, sizeof buf, "%.*f ± %.*f", decimals, c.mean, decimals,
                  c.half_width);
  return buf;
}

int Report(const std::string& out, int last) {
  const std::string grid_path = out + "/grid.txt";
  std::ifstream gin(grid_path);
  if (!gin) throw Failure{2, "DIR: " + grid_path + " not found"};
  std::stringstream ss;
  ss << gin.rdbuf();
  const Grid g = Grid::Parse(ss.str(), grid_path);
  fs::create_directories(out + "/report");
  for (const auto& scenario : g.scenarios) {
    const ScenarioPlan plan = Plan(g, scenario);
    const int M = plan.params.M;
    std::ostringstream md, csv;
    md << "Final mean episode reward per UAV, " << scenario << " ("
       << g.episodes << " episodes per run, mean over the last " << last
       << " iterations; built-in policies: 20 episodes), mean ± 95 % CI over "
          "seeds; n: seeds found. GUs: GUs paired per step.\n\n| method | n |";
    csv << "method,n";
    for (int m = 1; m <= M; ++m) {
      md << " UAV " << m << " |";
      csv << ",reward_uav" << m << ",reward_uav" << m << "_ci95";
    }
    md << " sum |";
    csv << ",reward_sum,reward_sum_ci95";
    for (int m = 1; m <= M; ++m) {
      md << " GUs " << m << " |";
      csv << ",gus_uav" << m << ",gus_uav" << m << "_ci95";
    }
    md << "\n|---|---|";
    for (int i = 0; i < 2 * M + 1; ++i) md << "---|";
    md << "\n";
    csv << "\n";
    std::vector<std::string> methods = kPolicies;
    methods.insert(methods.end(), g.algos.begin(), g.algos.end());
    for (const auto& method : methods) {
      const bool policy = std::find(kPolicies.begin(), kPolicies.end(),
                                    method) != kPolicies.end();
      std::vector<std::vector<double>> r(M), gu(M);
      std::vector<double> sum;
      for (uint64_t seed : g.seeds) {
        const std::string dir = RunDir(out, scenario, method, seed);
        Final f;
        const bool ok = policy ? FinalOfRollout(dir + "/rollout.txt", M, &f)
                               : (fs::exists(dir + "/done") &&
                                  FinalOfCsv(dir + "/train.csv", M, last, &f));
        if (!ok) continue;
        double s = 0;
        for (int m = 0; m < M; ++m) {
          r[m].push_back(f.reward[m]);
          gu[m].push_back(f.gus[m]);
          s += f.reward[m];
        }
        sum.push_back(s);
      }
      const int n = static_cast<int>(sum.size());
      md << "| " << method << " | " << n << " |";
      csv << method << "," << n;
      for (int m = 0; m < M; ++m) {
        const gamatr::MeanCi c = gamatr::MeanWithCi95(r[m]);
        md << " " << Cell(c, 1) << " |";
        csv << "," << c.mean << "," << c.half_width;
      }
      const gamatr::MeanCi cs = gamatr::MeanWithCi95(sum);
      md << " " << Cell(cs, 1) << " |";
      csv << "," << cs.mean << "," << cs.half_width;
      for (int m = 0; m < M; ++m) {
        const gamatr::MeanCi c = gamatr::MeanWithCi95(gu[m]);
        md << " " << Cell(c, 2) << " |";
        csv << "," << c.mean << "," << c.half_width;
      }
      md << "\n";
      csv << "\n";
    }
    const std::string base = out + "/report/table-" + scenario;
    std::ofstream(base + ".md") << md.str();
    std::ofstream(base + ".csv") << csv.str();
    std::cout << md.str() << "\n";
    Check(PlotCurves(g, out, scenario, plan), 1);
    std::printf("report: %s.md, %s.csv, curves-%s.png\n\n", base.c_str(),
                base.c_str(), scenario.c_str());
  }
  return 0;
}

std::string SelfDir(const char* argv0) {
  std::error_code ec;
  fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) p = fs::absolute(argv0);
  return p.parent_path().string();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gamatr-experiment: the paper's experiment grid"};
  app.require_subcommand(1);
  std::string scenarios = "paper-2x8", algos = "all", seeds = "1-5", out, bin;
  int episodes = 1000, envs = 4, jobs = 2, last = 5;
  std::vector<std::string> sets;
  CLI::App* run = app.add_subcommand("run", "run (or resume) the grid");
  run->add_option("--scenarios", scenarios, "comma-separated presets");
  run->add_option("--algos", algos, "comma-separated algorithms, or all");
  run->add_option("--seeds", seeds, "seeds: 1-5 or 1,3,7");
  run->add_option("--episodes", episodes, "episodes of T_max steps per run");
  run->add_option("--envs", envs, "envs per iteration");
  run->add_option("--jobs", jobs, "runs at a time (default 2)");
  run->add_option("--set", sets, "KEY=VALUE or train.KEY=VALUE for every run");
  run->add_option("--out", out, "grid directory")->required();
  run->add_option("--bin", bin, "directory of gamatr-train and gamatr-env");
  std::string dir;
  CLI::App* rep = app.add_subcommand("report", "tables of a grid");
  rep->add_option("DIR", dir, "grid directory")->required();
  rep->add_option("--last", last, "iterations averaged per run (default 5)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (*run) {
      Grid g;
      g.scenarios = SplitComma(scenarios);
      g.algos = algos == "all" ? kAlgos : SplitComma(algos);
      for (const auto& a : g.algos) {
        if (std::find(kAlgos.begin(), kAlgos.end(), a) == kAlgos.end())
          throw Failure{2, "--algos: unknown '" + a + "'"};
      }
      g.seeds = ParseSeeds(seeds);
      if (episodes < 1) throw Failure{2, "--episodes: must be >= 1"};
      if (envs < 1) throw Failure{2, "--envs: must be >= 1"};
      if (jobs < 1) throw Failure{2, "--jobs: must be >= 1"};
      g.episodes = episodes;
      g.envs = envs;
      g.sets = sets;
      for (const auto& s : g.scenarios) Plan(g, s);  // validates early
      if (bin.empty()) bin = SelfDir(argv[0]);
      return RunGrid(g, out, jobs, bin);
    }
    if (last < 1) throw Failure{2, "--last: must be >= 1"};
    return Report(dir, last);
  } catch (const Failure& f) {
    std::fprintf(stderr, "gamatr-experiment: error: %s\n", f.msg.c_str());
    return f.code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gamatr-experiment: error: %s\n", e.what());
    return 1;
  }
}
