// The sequential pairing protocol of SPEC section 2.
//
// Agents pick GUs one after another in the step's order. The agent at order
// position k (0-based) of M may take any subset of the still-free GUs with
//   1 <= |subset| <= free - (M - 1 - k),
// and the last agent (k = M - 1) must take every free GU. Hence every GU is
// served by exactly one UAV and every UAV serves at least one.
// Thread safety: all functions are pure.
#ifndef GAMATR_ENV_PAIRING_H_
#define GAMATR_ENV_PAIRING_H_

#include <cstdint>

#include "common/status.h"

namespace gamatr::env {

// The action mask of one agent. `allowed` has N entries owned by the caller.
struct PairingMask {
  uint8_t* allowed = nullptr;  // 1 where the GU is free and may be taken
  int num_free = 0;
  int min_count = 0;  // at least this many GUs must be taken
  int max_count = 0;  // at most this many
  bool must_take_all() const { return min_count == num_free; }
};

// Fills `mask` for the agent at `order_pos` of `M`, given `taken` (N
// entries, 1 where an earlier agent of this step took the GU). Returns an
// error if the state is infeasible (fewer free GUs than agents left).
Status ComputePairingMask(const uint8_t* taken, int N, int order_pos, int M,
                          PairingMask* mask);

// Checks a pairing choice (N entries of 0/1) against a mask; the message
// names the violated constraint.
Status CheckPairing(const uint8_t* choice, int N, const PairingMask& mask);

}  // namespace gamatr::env

#endif  // GAMATR_ENV_PAIRING_H_
