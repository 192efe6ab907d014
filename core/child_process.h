// Running a third-party reader where its crashes cannot reach us.
//
// assimp aborts on some corrupt files (an ai_assert in its triangulation) and loops forever on
// others; no check of ours can foresee every such input. RunInChildProcess runs the work in a
// forked child and hands back the bytes it produced: a crash, an abort or a hang in the child
// becomes an InputError of the caller, and a batch goes on with its next file.
#pragma once

#include <functional>
#include <string>

namespace gf {

// Runs `work` in a forked child process and returns the bytes it returned. An exception the work
// throws is rethrown here as InputError with its message. A child that dies of a signal or has
// not finished after `timeout_seconds` (it is killed) throws InputError("<what>: ..."). The child
// only runs `work` and then _exit()s: no atexit handlers, no destructors of the parent's objects.
std::string RunInChildProcess(const std::function<std::string()>& work,
                              double timeout_seconds,
                              const std::string& what);

}  // namespace gf
