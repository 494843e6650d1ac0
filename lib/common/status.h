// Status: the error-as-value type used inside gamatr's libraries.
//
// A Status is either OK or carries a code and a message. Messages name the
// offending field or input first, e.g. "N: must be >= M (M=3, N=2)".
// Thread safety: a Status is an immutable value; copies are independent.
#ifndef GAMATR_COMMON_STATUS_H_
#define GAMATR_COMMON_STATUS_H_

#include <string>
#include <utility>

namespace gamatr {

class Status {
 public:
  enum class Code {
    kOk = 0,
    kInvalidArgument,
    kNotFound,
    kIoError,
    kFailedPrecondition,
    kInternal,
    kTimeout,
    kUnavailable
  };

  Status() = default;
  static Status Ok() { return Status(); }
  static Status InvalidArgument(std::string msg) {
    return Status(Code::kInvalidArgument, std::move(msg));
  }
  static Status NotFound(std::string msg) {
    return Status(Code::kNotFound, std::move(msg));
  }
  static Status IoError(std::string msg) {
    return Status(Code::kIoError, std::move(msg));
  }
  static Status FailedPrecondition(std::string msg) {
    return Status(Code::kFailedPrecondition, std::move(msg));
  }
  static Status Internal(std::string msg) {
    return Status(Code::kInternal, std::move(msg));
  }
  static Status Timeout(std::string msg) {
    return Status(Code::kTimeout, std::move(msg));
  }
  static Status Unavailable(std::string msg) {
    return Status(Code::kUnavailable, std::move(msg));
  }

  bool ok() const { return code_ == Code::kOk; }
  Code code() const { return code_; }
  const std::string& message() const { return message_; }
  // "OK" or "<code name>: <message>".
  std::string ToString() const;

  // Returns a copy whose message is prefixed by `context + ": "`.
  Status WithContext(const std::string& context) const;

 private:
  Status(Code code, std::string msg) : code_(code), message_(std::move(msg)) {}
  Code code_ = Code::kOk;
  std::string message_;
};

}  // namespace gamatr

#define GAMATR_RETURN_IF_ERROR(expr) \
  do {                               \
    ::gamatr::Status _st = (expr);   \
    if (!_st.ok()) return _st;       \
  } while (0)

#endif  // GAMATR_COMMON_STATUS_H_
