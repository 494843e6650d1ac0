#include "common/gnuplot.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "common/paths.h"

namespace gamatr {

std::string GnuplotPng(const std::string& png, int width, int height) {
  return "set terminal pngcairo size " + std::to_string(width) + "," +
         std::to_string(height) + " font ',11'\nset termoption noenhanced\n" +
         "set output '" + png + "'\n";
}

Status Gnuplot(const std::string& dir, const std::string& script) {
  const std::string path = dir + "/.plot.gp", err = dir + "/.gnuplot.err";
  {
    std::ofstream f(path);
    f << script;
    if (!f) return Status::IoError(path + ": cannot write");
  }
  const int rc =
      std::system(("gnuplot '" + path + "' 2>'" + err + "'").c_str());
  if (rc != 0) {
    std::string text;
    (void)ReadFileToString(err, &text);
    return Status::Internal("gnuplot failed: " + text);
  }
  std::filesystem::remove(path);
  std::filesystem::remove(err);
  return Status::Ok();
}

}  // namespace gamatr
