// One evaluation case of the reward model, as JSON: UAV and GU positions,
// the pairing, the allocation options (and the draws the random options
// need), optional channel parameters. The result is
// {"rates_mbps": [[...] per UAV], "reward": [...]}. This is the decoder of
// `gamatr-env eval`'s input; any text is safe input.
// Thread safety: a pure function.
#ifndef GAMATR_ENV_EVAL_CASE_H_
#define GAMATR_ENV_EVAL_CASE_H_

#include <string>

#include "common/status.h"

namespace gamatr::env {

// InvalidArgument naming the field on a bad case.
Status EvalCase(const std::string& json_text, std::string* result_json);

}  // namespace gamatr::env

#endif  // GAMATR_ENV_EVAL_CASE_H_
