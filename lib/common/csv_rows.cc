#include "common/csv_rows.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace gamatr {

Status TrimCsvRows(const std::string& path, int64_t keep,
                   std::string* last_kept) {
  if (last_kept) last_kept->clear();
  std::ifstream in(path);
  if (!in) {
    if (!std::filesystem::exists(path)) return Status::Ok();
    return Status::IoError(path + ": cannot read");
  }
  std::string line, out, last;
  bool header = true, dropped = false;
  while (std::getline(in, line)) {
    if (header) {
      out += line + "\n";
      header = false;
      continue;
    }
    const int64_t it = std::atoll(line.c_str());
    if (line.find(',') == std::string::npos || it < 1 || it > keep) {
      dropped = true;
      continue;
    }
    out += line + "\n";
    last = line;
  }
  in.close();
  if (last_kept) *last_kept = last;
  if (!dropped) return Status::Ok();
  const std::string tmp = path + ".trim";
  {
    std::ofstream w(tmp, std::ios::trunc);
    w << out;
    w.flush();
    if (!w) return Status::IoError(tmp + ": cannot write");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    return Status::IoError(path + ": cannot replace with " + tmp);
  return Status::Ok();
}

}  // namespace gamatr
