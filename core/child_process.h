// Running a third-party reader where its crashes cannot reach us.
//
// assimp aborts on some corrupt files (an ai_assert in its triangulation) and loops forever on
// others; no check of ours can foresee every such input. RunInChildProcess runs the work in a
// forked child and hands back the bytes it produced: a crash, an abort or a hang in the child
// becomes an InputError of the caller, and a batch goes on with its next file.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

namespace gf {

// What the HDF5 and model-file readers' children may allocate beyond what the parent had: a
// damaged file can declare sizes libhdf5 or libtorch then allocate (the fuzzer found 4 GB), and a
// read the child finished is repeated in the parent. The largest file make study writes needs a few
// MB. (assimp and PCL children have no limit: a real scan may need more.)
inline constexpr size_t kReaderMemoryHeadroomBytes = size_t(1) << 30;

// Runs `work` in a forked child process and returns the bytes it returned. An exception the work
// throws is rethrown here as InputError with its message. A child that dies of a signal or has
// not finished after `timeout_seconds` (it is killed) throws InputError("<what>: ..."). The child
// only runs `work` and then _exit()s: no atexit handlers, no destructors of the parent's objects.
// `memory_headroom_bytes` > 0 caps the child's address space at the parent's plus that much
// (RLIMIT_AS): an allocation beyond it fails in the child (std::bad_alloc or the library's error).
std::string RunInChildProcess(const std::function<std::string()>& work,
                              double timeout_seconds,
                              const std::string& what,
                              size_t memory_headroom_bytes = 0);

}  // namespace gf
