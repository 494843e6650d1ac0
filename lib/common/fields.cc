#include "common/fields.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace gamatr {
namespace {

Status Bad(const char* key, const std::string& why) {
  return Status::InvalidArgument(std::string(key) + ": " + why);
}

}  // namespace

Status ParseIntField(const char* key, const std::string& value, int* out) {
  char* end = nullptr;
  errno = 0;
  long v = std::strtol(value.c_str(), &end, 10);
  if (value.empty() || *end != '\0' || errno != 0 || v < -1000000000 ||
      v > 1000000000) {
    return Bad(key, "expected an integer, got '" + value + "'");
  }
  *out = static_cast<int>(v);
  return Status::Ok();
}

Status ParseDoubleField(const char* key, const std::string& value,
                        double* out) {
  char* end = nullptr;
  errno = 0;
  double v = std::strtod(value.c_str(), &end);
  if (value.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v)) {
    return Bad(key, "expected a finite number, got '" + value + "'");
  }
  *out = v;
  return Status::Ok();
}

Status ParseBoolField(const char* key, const std::string& value, bool* out) {
  if (value == "true" || value == "1") {
    *out = true;
  } else if (value == "false" || value == "0") {
    *out = false;
  } else {
    return Bad(key, "expected true or false, got '" + value + "'");
  }
  return Status::Ok();
}

}  // namespace gamatr
