#include "core/batch_report.h"

#include "core/progress.h"

#include <spdlog/spdlog.h>

namespace gf {

void LogObjectBatch(const std::string& stage, const ObjectBatchReport& report, double seconds) {
  const std::string skipped =
      report.skipped.empty() ? "" : fmt::format(", {} skipped", report.skipped.size());
  spdlog::info("{}: {} objects written, {} already done{}, {} failed in {}",
               stage,
               report.written,
               report.already_done,
               skipped,
               report.failed.size(),
               FormatDuration(seconds));
}

void LogObjectFailures(const ObjectBatchReport& report) {
  for (const auto& [id, why] : report.skipped) spdlog::info("  skipped {}: {}", id, why);
  for (const auto& [id, reason] : report.failed) spdlog::error("  {}: {}", id, reason);
}

}  // namespace gf
