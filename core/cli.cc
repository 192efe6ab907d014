#include "core/cli.h"

#include "core/options.h"

#include <spdlog/spdlog.h>

#include <cstdio>
#include <exception>

namespace gf {

int RunCommandLine(const std::string& program,
                   const std::string& summary,
                   int argc,
                   const char* const* argv,
                   int first,
                   const std::function<void(OptionRegistry*)>& register_options,
                   const std::function<int()>& run) {
  try {
    OptionRegistry registry(program, summary);
    register_options(&registry);
    if (registry.Parse(argc, argv, first) == OptionRegistry::ParseResult::kHelp) {
      std::fputs(registry.Help().c_str(), stdout);
      return 0;
    }
    return run();
  } catch (const OptionError& e) {
    spdlog::error("{} (see {} --help)", e.what(), program);
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}

}  // namespace gf
