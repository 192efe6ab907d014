// What a kill between a trainer's last checkpoint and the files derived from it leaves: model.pt
// and curve.png missing, metrics.csv stale. Shared by the two trainers' resume tests.
#pragma once

#include "core/file_utils.h"

#include <cstdio>
#include <map>
#include <string>

namespace gf {
namespace testing {

// Returns the bytes model.pt, metrics.csv and curve.png of `dir` held before they were cut off.
inline std::map<std::string, std::string> CutOffRunOutputs(const std::string& dir) {
  std::map<std::string, std::string> written;
  for (const char* file : {"model.pt", "metrics.csv", "curve.png"})
    written[file] = ReadFileToString(dir + "/" + file);
  std::remove((dir + "/curve.png").c_str());
  std::remove((dir + "/model.pt").c_str());
  WriteFileAtomically(dir + "/metrics.csv", "stale");
  return written;
}

}  // namespace testing
}  // namespace gf
