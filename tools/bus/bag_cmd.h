// gamatr-bus record | info | play: bags (bus/bag.h) from the command line.
// Each returns the process's exit code; bad input throws tool::Failure.
// Thread safety: call from main only.
#ifndef GAMATR_TOOLS_BUS_BAG_CMD_H_
#define GAMATR_TOOLS_BUS_BAG_CMD_H_

#include <csignal>
#include <string>
#include <vector>

#include "bus/bus.h"

namespace gamatr::tool {

struct RecordFlags {
  std::string out;
  std::vector<std::string> topics;  // empty with all = true
  bool all = false;
  double max_size_mb = 0;  // with split: the size of a part
  bool split = false;
  std::string compress = "none";  // none | zstd
  int zstd_level = 1;
  double duration_s = 0;  // 0: until SIGINT / SIGTERM
  bool quiet = false;
};
// Records until *stop (SIGINT / SIGTERM) or the duration; prints the
// counts per topic.
int RunRecord(const bus::BusOptions& bus, const RecordFlags& f,
              volatile std::sig_atomic_t* stop);

// Prints what a bag holds; exits 2 if it is not a bag.
int RunInfo(const std::string& path);

struct PlayFlags {
  std::string bag;
  double rate = 1.0;
  std::vector<std::string> topics;
  bool loop = false;
  int loops = 1;
  bool start_paused = false;
  int wait_readers = 0;
  double linger_s = 0;
};
int RunPlay(const bus::BusOptions& bus, const PlayFlags& f,
            volatile std::sig_atomic_t* stop);

}  // namespace gamatr::tool

#endif  // GAMATR_TOOLS_BUS_BAG_CMD_H_
