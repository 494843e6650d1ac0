// DDS domain ids, without the bus's dependencies (tools that start runs
// on several domains include this alone).
// Thread safety: constants.
#ifndef GAMATR_BUS_DOMAIN_H_
#define GAMATR_BUS_DOMAIN_H_

#include <cstdint>

namespace gamatr::bus {

// The largest DDS domain id (the spec's port mapping leaves room for 230).
constexpr uint32_t kMaxDomainId = 230;

}  // namespace gamatr::bus

#endif  // GAMATR_BUS_DOMAIN_H_
