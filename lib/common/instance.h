// Instance ids: what a process calls itself in its Hello, unique per
// process start ("<role>-<host>-<pid>-<8 hex digits>"), and random ids.
// Thread safety: safe to call from any thread.
#ifndef GAMATR_COMMON_INSTANCE_H_
#define GAMATR_COMMON_INSTANCE_H_

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <random>
#include <string>

#include "common/clock.h"

namespace gamatr {

// A random 64-bit id, never 0 (0 means "none" in the protocol's ids).
inline uint64_t RandomNonZeroId() {
  std::random_device rd;
  const uint64_t r = (static_cast<uint64_t>(rd()) << 32) ^ rd();
  return r == 0 ? 1 : r;
}

// "<role>-<host>-<pid>-<8 random hex digits>": a restarted process with the
// same pid (a container's pid 1) still gets a new id.
inline std::string MakeInstanceId(const std::string& role) {
  char suffix[16];
  std::snprintf(suffix, sizeof suffix, "%08x",
                static_cast<unsigned>(RandomNonZeroId() & 0xffffffffu));
  return role + "-" + HostName() + "-" + std::to_string(::getpid()) + "-" +
         suffix;
}

}  // namespace gamatr

#endif  // GAMATR_COMMON_INSTANCE_H_
