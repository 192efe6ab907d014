// The shape every stage executable shares: parse options, print help, run, map errors to exit
// codes.
#pragma once

#include <functional>
#include <string>

namespace gf {

class OptionRegistry;

// Registers the options (`register_options`), parses argv[first..argc), prints the help for --help,
// then calls `run` and returns its exit code. Bad options print the error and exit 2; any other
// exception prints its message and exits 1. Stage mains stay a few lines long, and tests call the
// typed RunX functions directly instead.
int RunCommandLine(const std::string& program,
                   const std::string& summary,
                   int argc,
                   const char* const* argv,
                   int first,
                   const std::function<void(OptionRegistry*)>& register_options,
                   const std::function<int()>& run);

}  // namespace gf
