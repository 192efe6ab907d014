// Deterministic mutations of valid files, for the readers' mutation tests (issue 19): every reader
// of outside data must end each mutated file in success or a clear error that names the file —
// never a crash, a hang or a huge allocation (`make sanitize` caps allocations at 1 GiB).
#pragma once

#include "core/rng.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <exception>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>

namespace gf {
namespace testing {

inline std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Mutation `index` of `original`: cut short, bits flipped, bytes set to 0xff or 0 (huge or zero
// counts in binary headers), a chunk deleted or repeated, or a number in the text replaced by a
// huge, negative or non-numeric one. The same (original, index) always gives the same bytes.
inline std::string MutateBytes(const std::string& original, int index) {
  Rng rng(0x6d757461, 0, static_cast<uint64_t>(index));
  std::string bytes = original;
  if (bytes.empty()) return bytes;
  const auto position = [&] {
    return static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(bytes.size()) - 1));
  };
  switch (index % 6) {
    case 0:  // truncated
      bytes.resize(position());
      break;
    case 1:  // a few bits flipped
      for (int k = static_cast<int>(rng.UniformInt(1, 8)); k > 0; --k)
        bytes[position()] ^= static_cast<char>(1 << rng.UniformInt(0, 7));
      break;
    case 2: {  // a run of 0xff or 0 bytes: counts and sizes become huge or zero
      const size_t at = position();
      const size_t n = std::min<size_t>(bytes.size() - at, rng.UniformInt(1, 8));
      std::fill_n(bytes.begin() + at, n, rng.Bernoulli(0.5) ? '\xff' : '\0');
      break;
    }
    case 3: {  // a chunk deleted
      const size_t at = position();
      bytes.erase(at, static_cast<size_t>(rng.UniformInt(1, 64)));
      break;
    }
    case 4: {  // a chunk repeated
      const size_t at = position();
      bytes.insert(at, bytes.substr(at, static_cast<size_t>(rng.UniformInt(1, 64))));
      break;
    }
    default: {  // a number replaced (text formats: counts in headers, coordinates, indices)
      static const char* kNumbers[] = {
          "99999999999", "-1", "2147483648", "1e308", "nan", "-0", "18446744073709551615", "x"};
      size_t at = position();
      while (at < bytes.size() && !std::isdigit(static_cast<unsigned char>(bytes[at]))) ++at;
      size_t end = at;
      while (end < bytes.size() && std::isdigit(static_cast<unsigned char>(bytes[end]))) ++end;
      bytes.replace(at, end - at, kNumbers[rng.UniformInt(0, 7)]);
      break;
    }
  }
  return bytes;
}

struct MutationTally {
  int accepted = 0;   // read without error
  int refused = 0;    // a std::exception whose message names the file
  int contained = 0;  // of those: the third-party reader crashed or hung in its child process
};

// Calls write(i, path) then read(path) for i in [0, count). A refusal must be a std::exception
// naming `path`; anything else fails the test. A crash or hang ends the test binary (and so fails
// it). `what` names the inputs in the printed tally.
inline MutationTally RunReaderOn(const std::string& what,
                                 const std::string& path,
                                 int count,
                                 const std::function<void(int, const std::string&)>& write,
                                 const std::function<void(const std::string&)>& read) {
  MutationTally tally;
  int unnamed = 0;
  for (int i = 0; i < count; ++i) {
    write(i, path);
    try {
      read(path);
      ++tally.accepted;
    } catch (const std::exception& e) {
      ++tally.refused;
      const std::string message = e.what();
      if (message.find("the reader crashed") != std::string::npos ||
          message.find("did not finish within") != std::string::npos)
        ++tally.contained;
      if (message.find(path) == std::string::npos && ++unnamed <= 3) {
        ADD_FAILURE() << what << " mutation " << i
                      << ": the error does not name the file: " << message;
      }
    }
  }
  EXPECT_EQ(unnamed, 0) << what << ": errors that do not name the file";
  std::printf("%s: %d read, %d refused (%d of them crashes or hangs contained)\n",
              what.c_str(),
              tally.accepted,
              tally.refused,
              tally.contained);
  return tally;
}

// `count` byte mutations of the file `original` (MutateBytes), each read as RunReaderOn says.
inline MutationTally RunMutations(const std::string& original,
                                  const std::string& path,
                                  int count,
                                  const std::function<void(const std::string&)>& read) {
  const std::string bytes = ReadBytes(original);
  EXPECT_FALSE(bytes.empty()) << original;
  const auto write = [&](int i, const std::string& to) {
    std::ofstream out(to, std::ios::binary | std::ios::trunc);
    const std::string mutated = MutateBytes(bytes, i);
    out.write(mutated.data(), static_cast<std::streamsize>(mutated.size()));
  };
  return RunReaderOn("mutations of " + original, path, count, write, read);
}

}  // namespace testing
}  // namespace gf
