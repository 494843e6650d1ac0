#include "jobs.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <thread>

#include "grid.h"

namespace gamatr::experiment {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

pid_t Spawn(const Job& j) {
  pid_t pid = fork();
  if (pid != 0) return pid;
  int fd =
      ::open(j.log.c_str(),
             O_WRONLY | O_CREAT | (j.append_log ? O_APPEND : O_TRUNC), 0644);
  if (fd >= 0) {
    dup2(fd, 1);
    dup2(fd, 2);
    ::close(fd);
  }
  for (const auto& e : j.env) putenv(const_cast<char*>(e.c_str()));
  std::vector<char*> argv;
  for (const auto& a : j.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  execv(argv[0], argv.data());
  std::perror("gamatr-experiment: exec");
  _exit(127);
}

bool Succeeded(const Job& j, int status) {
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 &&
         (j.curve.empty() || CsvRows(j.curve) >= j.rows);
}

}  // namespace

std::string Hms(double s) {
  if (!(s >= 0) || !std::isfinite(s)) return "--:--:--";
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02ld:%02ld:%02ld", t / 3600, t / 60 % 60,
                t % 60);
  return buf;
}

RunStats RunJobs(std::vector<Job>* todo, int parallel,
                 const std::function<void(double, int, int)>& progress) {
  signal(SIGINT, OnSignal);
  signal(SIGTERM, OnSignal);
  RunStats st;
  const auto t0 = std::chrono::steady_clock::now();
  size_t next = 0;
  std::vector<Job*> running;
  double last_print = -1e9;
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
        .count();
  };
  while ((next < todo->size() || !running.empty()) && !g_stop) {
    while (next < todo->size() && static_cast<int>(running.size()) < parallel) {
      Job& j = (*todo)[next++];
      j.pid = Spawn(j);
      running.push_back(&j);
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0) {
      for (size_t i = 0; i < running.size(); ++i) {
        Job& j = *running[i];
        if (j.pid != pid) continue;
        if (Succeeded(j, status)) {
          std::ofstream(j.dir + "/done") << "ok\n";
          if (j.counted) ++st.finished;
        } else {
          ++st.failed;
          std::fprintf(stderr, "gamatr-experiment: %s failed (see %s)\n",
                       j.dir.c_str(), j.log.c_str());
        }
        running.erase(running.begin() + i);
        break;
      }
      continue;
    }
    const double el = elapsed();
    if (el - last_print >= 5) {
      last_print = el;
      progress(el, static_cast<int>(running.size()), st.finished);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  if (g_stop) {
    for (Job* j : running) kill(j->pid, SIGTERM);
    for (Job* j : running) waitpid(j->pid, nullptr, 0);
    st.stopped = true;
    return st;
  }
  progress(elapsed(), 0, st.finished);
  return st;
}

}  // namespace gamatr::experiment
