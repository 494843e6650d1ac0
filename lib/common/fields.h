// Field tables: key=value access to the members of a plain options struct,
// shared by every options type that is set from config files and --set.
//
// A table lists one FieldRef per member; ApplyField parses a value into the
// member with that key (errors name the key), DescribeFields prints every
// member as key=value lines, FieldKeys lists the keys in table order.
// Thread safety: the functions are pure; tables are immutable.
#ifndef GAMATR_COMMON_FIELDS_H_
#define GAMATR_COMMON_FIELDS_H_

#include <sstream>
#include <string>
#include <vector>

#include "common/status.h"

namespace gamatr {

// Parse a whole string; the error message starts with `key`.
Status ParseIntField(const char* key, const std::string& value, int* out);
Status ParseDoubleField(const char* key, const std::string& value,
                        double* out);  // finite numbers only
Status ParseBoolField(const char* key, const std::string& value,
                      bool* out);  // true / false / 1 / 0

template <typename T>
struct FieldRef {
  enum class Kind { kInt, kDouble, kBool, kString };
  const char* key;
  Kind kind;
  int T::*i = nullptr;
  double T::*d = nullptr;
  bool T::*b = nullptr;
  std::string T::*s = nullptr;

  static FieldRef Int(const char* k, int T::*m) {
    return {k, Kind::kInt, m, nullptr, nullptr, nullptr};
  }
  static FieldRef Double(const char* k, double T::*m) {
    return {k, Kind::kDouble, nullptr, m, nullptr, nullptr};
  }
  static FieldRef Bool(const char* k, bool T::*m) {
    return {k, Kind::kBool, nullptr, nullptr, m, nullptr};
  }
  static FieldRef String(const char* k, std::string T::*m) {
    return {k, Kind::kString, nullptr, nullptr, nullptr, m};
  }
};

template <typename T>
std::vector<std::string> FieldKeys(const std::vector<FieldRef<T>>& table) {
  std::vector<std::string> keys;
  for (const auto& f : table) keys.emplace_back(f.key);
  return keys;
}

// Sets the member named `key`. An unknown key is an error that names
// `prefix + key` and lists the known keys.
template <typename T>
Status ApplyField(const std::vector<FieldRef<T>>& table,
                  const std::string& prefix, const std::string& key,
                  const std::string& value, T* obj) {
  using Kind = typename FieldRef<T>::Kind;
  for (const auto& f : table) {
    if (key != f.key) continue;
    switch (f.kind) {
      case Kind::kInt:
        return ParseIntField(f.key, value, &(obj->*(f.i)));
      case Kind::kDouble:
        return ParseDoubleField(f.key, value, &(obj->*(f.d)));
      case Kind::kBool:
        return ParseBoolField(f.key, value, &(obj->*(f.b)));
      case Kind::kString:
        obj->*(f.s) = value;
        return Status::Ok();
    }
  }
  std::string known;
  for (const auto& f : table)
    known += (known.empty() ? "" : ", ") + std::string(f.key);
  return Status::InvalidArgument(prefix + key +
                                 ": unknown key (known: " + known + ")");
}

// "key=value" lines of every member, doubles with full precision.
template <typename T>
std::string DescribeFields(const std::vector<FieldRef<T>>& table,
                           const T& obj) {
  using Kind = typename FieldRef<T>::Kind;
  std::ostringstream os;
  os.precision(17);
  for (const auto& f : table) {
    os << f.key << "=";
    switch (f.kind) {
      case Kind::kInt:
        os << obj.*(f.i);
        break;
      case Kind::kDouble:
        os << obj.*(f.d);
        break;
      case Kind::kBool:
        os << (obj.*(f.b) ? "true" : "false");
        break;
      case Kind::kString:
        os << obj.*(f.s);
        break;
    }
    os << "\n";
  }
  return os.str();
}

}  // namespace gamatr

#endif  // GAMATR_COMMON_FIELDS_H_
