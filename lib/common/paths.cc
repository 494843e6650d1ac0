#include "common/paths.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

namespace fs = std::filesystem;

namespace gamatr {

Status CheckWritableFile(const std::string& field, const std::string& path) {
  if (path.empty()) return Status::InvalidArgument(field + ": empty path");
  std::error_code ec;
  const fs::path p(path);
  if (fs::is_directory(p, ec))
    return Status::InvalidArgument(field + ": " + path + " is a directory");
  fs::path dir = p.parent_path();
  if (dir.empty()) dir = ".";
  if (!fs::is_directory(dir, ec)) {
    return Status::InvalidArgument(field + ": " + path + ": directory " +
                                   dir.string() + " does not exist");
  }
  if (::access(dir.c_str(), W_OK) != 0) {
    return Status::InvalidArgument(field + ": " + path + ": directory " +
                                   dir.string() + " is not writable");
  }
  if (fs::exists(p, ec) && ::access(p.c_str(), W_OK) != 0)
    return Status::InvalidArgument(field + ": " + path + " is not writable");
  return Status::Ok();
}

Status CheckReadableFile(const std::string& field, const std::string& path) {
  std::error_code ec;
  const fs::path p(path);
  if (!fs::is_regular_file(p, ec))
    return Status::InvalidArgument(field + ": " + path + ": no such file");
  if (::access(p.c_str(), R_OK) != 0)
    return Status::InvalidArgument(field + ": " + path + " is not readable");
  if (fs::file_size(p, ec) == 0)
    return Status::InvalidArgument(field + ": " + path + " is empty");
  return Status::Ok();
}

Status ReadFileToString(const std::string& path, std::string* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::IoError(path + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Status::IoError(path + ": read failed");
  *out = ss.str();
  return Status::Ok();
}

}  // namespace gamatr
