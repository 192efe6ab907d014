// How a stage's loop over the objects of a set ended: objects written, objects a previous run had
// already finished (their output file exists), objects the stage does not apply to (skipped) and
// objects that failed, each with its reason. A batch isolates a bad object and goes on; the command
// exits 1 when any failed. The loop itself is core/object_batch.h.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace gf {

struct ObjectBatchReport {
  int written = 0;
  int already_done = 0;
  std::vector<std::pair<std::string, std::string>> skipped;  // (object id, why)
  std::vector<std::pair<std::string, std::string>> failed;   // (object id, reason)
  bool ok() const { return failed.empty(); }
};

// Logs "<stage>: N objects written, M already done, K failed in <duration>" (and ", S skipped"
// when some were).
void LogObjectBatch(const std::string& stage, const ObjectBatchReport& report, double seconds);
// Logs one line per skipped object, then one error line per failed object (call last, so the
// reasons end the summary).
void LogObjectFailures(const ObjectBatchReport& report);

}  // namespace gf
