// Fuzz target: received policy weights, as a sim takes them: parse,
// bus::CheckMessage, then ApplyWeights into a policy net (obs 24, 4 GUs,
// hidden [8, 8]), whose tensor names and shapes the message must match.
// Byte 0 bit 0 sets the message's checksum to the right one first, so
// that inputs get past the checksum to ApplyWeights; the rest is the
// message.
#include <google/protobuf/stubs/logging.h>

#include <cstdint>

#include "bus/bus.h"
#include "gamatr.pb.h"
#include "rl/policy_net.h"
#include "runtime/weights.h"

// Protobuf's parse warnings (invalid UTF-8 in a string field) are expected
// here by the million; they are discarded.
static const bool kQuietProtobuf = [] {
  google::protobuf::SetLogHandler(nullptr);
  return true;
}();

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static gamatr::rl::PolicyNet net = [] {
    gamatr::rl::PolicyNetOptions o;
    o.obs_dim = 24;
    o.num_gus = 4;
    o.hidden = {8, 8};
    return gamatr::rl::PolicyNet(o);
  }();
  if (size < 1) return 0;
  gamatr::msg::PolicyWeights w;
  if (!w.ParseFromArray(data + 1, static_cast<int>(size - 1))) return 0;
  if (data[0] & 1) w.set_checksum(gamatr::bus::WeightsChecksum(w));
  if (!gamatr::bus::CheckMessage(w).ok()) return 0;
  (void)gamatr::runtime::ApplyWeights(w, &net);
  return 0;
}
