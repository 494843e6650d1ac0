// What every service shares: the flags that reach the bus of a run, and
// the stop flag that SIGINT / SIGTERM set.
#ifndef GAMATR_SERVICES_COMMON_FLAGS_H_
#define GAMATR_SERVICES_COMMON_FLAGS_H_

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdlib>
#include <string>

#include "bus/bus.h"

namespace gamatr::services {

struct BusFlags {
  uint32_t domain = 0;
  std::string prefix = "gamatr";
  std::string dds_config = "loopback";
  double lease_s = 2.0;
  std::string secure_dir;

  void Add(CLI::App* app) {
    app->add_option("--domain", domain,
                    "DDS domain id of the run (env GAMATR_DOMAIN)")
        ->envname("GAMATR_DOMAIN")
        ->check(CLI::Range(0u, bus::kMaxDomainId));
    app->add_option("--prefix", prefix,
                    "topic prefix of the run (env GAMATR_PREFIX)");
    app->add_option(
        "--dds-config", dds_config,
        "Cyclone config: loopback, file://PATH, XML, or '' for CYCLONEDDS_URI "
        "(env GAMATR_DDS_CONFIG)");
    app->add_option("--lease", lease_s, "liveliness lease, seconds");
    app->add_option("--secure", secure_dir,
                    "DDS Security: credentials directory of this identity "
                    "(deploy/pki.sh; env GAMATR_DDS_SECURITY)");
    if (const char* v = std::getenv("GAMATR_PREFIX")) prefix = v;
    if (const char* v = std::getenv("GAMATR_DDS_CONFIG")) dds_config = v;
    if (const char* v = std::getenv("GAMATR_DDS_SECURITY")) secure_dir = v;
  }
  bus::BusOptions Options() const {
    bus::BusOptions o;
    o.domain_id = domain;
    o.topic_prefix = prefix;
    o.config = dds_config;
    o.qos.liveliness_lease_s = lease_s;
    o.security_dir = secure_dir;
    return o;
  }
};

// Installs SIGINT and SIGTERM handlers that set the returned flag (the
// service's loops poll it and shut down cleanly). Call once, from main.
inline const std::atomic<bool>& InstallStopSignals() {
  static std::atomic<bool> stop{false};
  auto on_signal = [](int) { stop = true; };
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  return stop;
}

}  // namespace gamatr::services

#endif  // GAMATR_SERVICES_COMMON_FLAGS_H_
