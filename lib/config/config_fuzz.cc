// Fuzz target: a YAML config file and --set flags, as every tool reads
// them. The input up to the first NUL byte is the file; each line after it
// is one --set flag. The result goes through env::MakeParams.
#include <cstdint>
#include <sstream>
#include <string>

#include "config/config.h"
#include "env/params.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string in(reinterpret_cast<const char*>(data), size);
  const size_t nul = in.find('\0');
  gamatr::config::Config c;
  if (!gamatr::config::ParseConfig(in.substr(0, nul), "fuzz", &c).ok())
    return 0;
  if (nul != std::string::npos) {
    std::istringstream flags(in.substr(nul + 1));
    for (std::string f; std::getline(flags, f);)
      if (!gamatr::config::ApplySetFlag(f, &c).ok()) return 0;
  }
  const auto s = c.top.find("scenario");
  gamatr::env::EnvParams p;
  (void)gamatr::env::MakeParams(s == c.top.end() ? "paper-2x8" : s->second,
                                c.sections["env"], &p);
  return 0;
}
