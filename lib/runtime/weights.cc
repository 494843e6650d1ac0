#include "runtime/weights.h"

#include "bus/bus.h"

namespace gamatr::runtime {

msg::PolicyWeights ToWeightsMessage(const rl::PolicyNet& net,
                                    const std::string& run, int64_t version,
                                    int agent) {
  msg::PolicyWeights w;
  w.set_run(run);
  w.set_version(version);
  w.set_agent(static_cast<uint32_t>(agent));
  rl::TensorsToMessage(net, &w);
  w.set_checksum(bus::WeightsChecksum(w));
  return w;
}

}  // namespace gamatr::runtime
