#include "env/pairing.h"

#include <string>

#include "env/simd.h"

namespace gamatr::env {

GAMATR_ENV_CLONES Status ComputePairingMask(const uint8_t* taken, int N,
                                            int order_pos, int M,
                                            PairingMask* mask) {
  if (order_pos < 0 || order_pos >= M) {
    return Status::InvalidArgument("order_pos: must be in [0, M) (got " +
                                   std::to_string(order_pos) + ")");
  }
  int num_free = 0;
  // A local pointer: through mask->allowed the byte stores would make the
  // compiler reload it at every GU.
  uint8_t* __restrict allowed = mask->allowed;
  for (int n = 0; n < N; ++n) {
    const uint8_t f = taken[n] == 0;
    allowed[n] = f;
    num_free += f;
  }
  int later = M - 1 - order_pos;
  mask->num_free = num_free;
  if (num_free < later + 1) {
    return Status::FailedPrecondition(
        "pairing: " + std::to_string(num_free) + " free GUs for " +
        std::to_string(later + 1) + " remaining agents");
  }
  if (later == 0) {
    mask->min_count = mask->max_count = num_free;
  } else {
    mask->min_count = 1;
    mask->max_count = num_free - later;
  }
  return Status::Ok();
}

Status CheckPairing(const uint8_t* choice, int N, const PairingMask& mask) {
  int count = 0;
  for (int n = 0; n < N; ++n) {
    if (!choice[n]) continue;
    if (!mask.allowed[n]) {
      return Status::InvalidArgument("pairing: GU " + std::to_string(n) +
                                     " is not free");
    }
    ++count;
  }
  if (count < mask.min_count || count > mask.max_count) {
    return Status::InvalidArgument(
        "pairing: takes " + std::to_string(count) + " GUs, must take " +
        (mask.min_count == mask.max_count
             ? std::to_string(mask.min_count)
             : "between " + std::to_string(mask.min_count) + " and " +
                   std::to_string(mask.max_count)));
  }
  return Status::Ok();
}

}  // namespace gamatr::env
