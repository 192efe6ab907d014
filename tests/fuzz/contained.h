// What the fuzz targets print when a third-party reader crashed or hung in its child process
// (core/child_process.h): scripts/fuzz.sh counts these lines. Under ASan a crashing child prints
// its report and exits with status 1 instead of dying of the signal, hence the third message.
// Matched at the start of the message, which the input cannot write (a reader's message may quote
// the input, and libFuzzer learns the strings compared here).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace gf {

// True when `message` (a reader's refusal of `path`) says its child process crashed or hung.
// GF_FUZZ_KEEP_CONTAINED=<folder>: such inputs are also copied there (contained_<n><extension>),
// to rerun them in a normal build.
inline bool ReportIfContained(const std::string& path, const std::string& message) {
  for (const char* what : {": the reader crashed on this file",
                           ": the reader process ended without a result",
                           ": the reader did not finish within"}) {
    if (message.rfind(path + what, 0) == 0) {
      std::fprintf(stderr, "gf-fuzz contained: %s\n", message.substr(0, 300).c_str());
      if (const char* folder = std::getenv("GF_FUZZ_KEEP_CONTAINED")) {
        static int kept = 0;  // per process, for unique names
        std::error_code ignored;
        std::filesystem::copy_file(path,
                                   std::string(folder) + "/contained_" + std::to_string(kept++) +
                                       std::filesystem::path(path).extension().string(),
                                   std::filesystem::copy_options::overwrite_existing,
                                   ignored);
      }
      return true;
    }
  }
  return false;
}

}  // namespace gf
