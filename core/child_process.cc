#include "core/child_process.h"

#include "core/errors.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <new>
#include <string>

namespace gf {
namespace {

// Writes all of `bytes` to `fd`; false when the pipe broke.
bool WriteAll(int fd, const std::string& bytes) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<size_t>(n);
  }
  return true;
}

// Reaps the child; kills it first when `kill_it`.
int Reap(pid_t child, bool kill_it) {
  if (kill_it) ::kill(child, SIGKILL);
  int status = 0;
  while (::waitpid(child, &status, 0) < 0 && errno == EINTR) {
  }
  return status;
}

// The process's address-space size in bytes (/proc/self/statm), 0 if unknown. Plain syscalls:
// it runs in a child forked from a threaded process.
size_t AddressSpaceBytes() {
  const int fd = ::open("/proc/self/statm", O_RDONLY);
  if (fd < 0) return 0;
  char text[64] = {};
  const ssize_t n = ::read(fd, text, sizeof(text) - 1);
  ::close(fd);
  if (n <= 0) return 0;
  return static_cast<size_t>(std::strtoull(text, nullptr, 10)) *
         static_cast<size_t>(::sysconf(_SC_PAGESIZE));
}

// Caps the address space at its current size plus `headroom` bytes (or the hard limit the process
// already has, if lower); false if it could not.
bool LimitAddressSpace(size_t headroom) {
  const size_t now = AddressSpaceBytes();
  rlimit limit{};
  if (now == 0 || ::getrlimit(RLIMIT_AS, &limit) != 0) return false;
  const rlim_t wanted = static_cast<rlim_t>(now + headroom);
  limit.rlim_cur = limit.rlim_max == RLIM_INFINITY ? wanted : std::min(wanted, limit.rlim_max);
  return ::setrlimit(RLIMIT_AS, &limit) == 0;
}

}  // namespace

std::string RunInChildProcess(const std::function<std::string()>& work,
                              double timeout_seconds,
                              const std::string& what,
                              size_t memory_headroom_bytes) {
  int fds[2];
  if (::pipe(fds) != 0) throw InputError(what + ": cannot create a pipe: " + std::strerror(errno));
  // Unwritten stdio buffers would be written twice: by us, and by a child that aborts.
  std::fflush(nullptr);
  const pid_t child = ::fork();
  if (child < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw InputError(what + ": cannot fork a reader process: " + std::strerror(errno));
  }
  if (child == 0) {
    ::close(fds[0]);
    // First byte: 'K' and the result, or 'E' and the error message.
    std::string message;
    try {
      if (memory_headroom_bytes > 0 && !LimitAddressSpace(memory_headroom_bytes)) {
        throw InputError(what + ": cannot limit the reader process's memory");
      }
      message = "K" + work();
    } catch (const std::bad_alloc&) {
      message =
          "E" + what + ": the reader needed more memory than it may use" +
          (memory_headroom_bytes > 0 ? " (" + std::to_string(memory_headroom_bytes >> 20) + " MB)"
                                     : std::string()) +
          "; the file is probably corrupt";
    } catch (const std::exception& e) {
      message = std::string("E") + e.what();
    } catch (...) {
      message = "Eunknown exception";
    }
    _exit(WriteAll(fds[1], message) ? 0 : 1);
  }
  ::close(fds[1]);
  std::string received;
  char buffer[1 << 16];
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_seconds);
  bool timed_out = false;
  for (;;) {
    const double left =
        std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0.0) {
      timed_out = true;
      break;
    }
    pollfd pfd{fds[0], POLLIN, 0};
    const int ready = ::poll(&pfd, 1, static_cast<int>(std::min(left * 1e3, 1e6)) + 1);
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) continue;  // re-check the deadline
    const ssize_t n = ::read(fds[0], buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // end of file: the child is done (or died)
    received.append(buffer, static_cast<size_t>(n));
  }
  ::close(fds[0]);
  const int status = Reap(child, timed_out);
  if (timed_out) {
    throw InputError(what + ": the reader did not finish within " +
                     std::to_string(static_cast<int>(timeout_seconds)) +
                     " s and was stopped (a corrupt file?)");
  }
  if (WIFSIGNALED(status)) {
    throw InputError(what + ": the reader crashed on this file (signal " +
                     std::to_string(WTERMSIG(status)) + ", " + ::strsignal(WTERMSIG(status)) +
                     "); the file is probably corrupt");
  }
  if (received.empty() || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw InputError(what + ": the reader process ended without a result (exit status " +
                     std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + ")");
  }
  if (received[0] == 'E') throw InputError(received.substr(1));
  return received.substr(1);
}

}  // namespace gf
