// Fuzz target: a received trajectory segment, as the learner takes it:
// parse, bus::CheckMessage, CheckSegment against a group's batch, then
// DecodeSegment. Bytes 0-3 shape the batch (T 1-16, K 1-4, N 1-16, D
// 1-64, M = 2); the rest is the segment.
#include <google/protobuf/stubs/logging.h>

#include <cstdint>

#include "bus/bus.h"
#include "gamatr.pb.h"
#include "rl/batch.h"
#include "runtime/trajectory.h"

// Protobuf's parse warnings (invalid UTF-8 in a string field) are expected
// here by the million; they are discarded.
static const bool kQuietProtobuf = [] {
  google::protobuf::SetLogHandler(nullptr);
  return true;
}();

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 4) return 0;
  gamatr::rl::RolloutBatch b;
  b.Resize(1 + data[0] % 16, 1 + data[1] % 4, 2, 1 + data[2] % 16,
           1 + data[3] % 64);
  gamatr::msg::TrajectorySegment s;
  if (!s.ParseFromArray(data + 4, static_cast<int>(size - 4))) return 0;
  if (!gamatr::bus::CheckMessage(s).ok()) return 0;
  if (!gamatr::runtime::CheckSegment(s, b).ok()) return 0;
  gamatr::runtime::DecodeSegment(s, &b);
  return 0;
}
