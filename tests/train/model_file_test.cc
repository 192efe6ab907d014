#include "train/model_file.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/rng.h"

#include "common/temp_dir.h"
#include <gtest/gtest.h>

namespace gf {
namespace {

// A file that is not a libtorch archive (random bytes, or text) gets one line naming it, not
// libtorch's backtrace.
TEST(ReadModelFile, NotAModelIsOneLine) {
  const std::string dir = FreshTempDir("model_file");
  Rng rng(11, 0, 0);
  std::string bytes(4096, '\0');
  for (char& c : bytes) c = static_cast<char>(rng.UniformInt(0, 255));
  for (const std::string& content : {bytes, std::string("{\"not\": \"a model\"}\n")}) {
    const std::string path = dir + "/model.pt";
    WriteFileAtomically(path, content);
    try {
      ReadModelFile(path);
      FAIL() << "expected InputError";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind(path + ": not a readable gf-train model file", 0), 0u) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
      EXPECT_EQ(message.find("frame #"), std::string::npos) << message;
    }
  }
}

}  // namespace
}  // namespace gf
