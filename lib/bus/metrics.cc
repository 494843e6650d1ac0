#include "bus/metrics.h"

#include <cstdlib>

namespace gamatr::bus::metrics {

std::string SimSource(uint32_t worker, uint32_t agent) {
  return "sim/" + std::to_string(worker) + "/" + std::to_string(agent);
}

bool IsSimSource(const std::string& source) {
  return source.rfind("sim/", 0) == 0;
}

std::string Label(const msg::Metric& m, const char* key) {
  auto it = m.labels().find(key);
  return it == m.labels().end() ? std::string() : it->second;
}

int Uav(const msg::Metric& m) {
  return std::atoi(Label(m, label::kUav).c_str());
}

}  // namespace gamatr::bus::metrics
