// One fuzz input's run, shared by the targets (readers_fuzz.cc, model_file_fuzz.cc), and what they
// print when a third-party reader crashed or hung in its child process (core/child_process.h):
// scripts/fuzz.sh counts these lines. Under ASan a crashing child prints
// its report and exits with status 1 instead of dying of the signal, hence the third message.
// Matched at the start of the message, which the input cannot write (a reader's message may quote
// the input, and libFuzzer learns the strings compared here).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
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

// Writes the input to `path` and reads it with `read`. A refusal (a std::exception) is what a
// reader should do with a bad file; GF_FUZZ_VERBOSE=1 prints every refusal and every success.
inline void ReadFuzzInput(const std::string& path,
                          const uint8_t* data,
                          size_t size,
                          const std::function<void(const std::string&)>& read) {
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    read(path);
    if (std::getenv("GF_FUZZ_VERBOSE")) std::fprintf(stderr, "read\n");
  } catch (const std::exception& e) {
    if (!ReportIfContained(path, e.what()) && std::getenv("GF_FUZZ_VERBOSE")) {
      std::fprintf(stderr, "refused: %.300s\n", e.what());
    }
  }
}

}  // namespace gf
