// Files that are either complete or absent.
//
// Every output of the toolchain is written to a temporary name in the destination folder and
// renamed when complete, so a file that exists is whole, even after kill -9 (rename is atomic on
// POSIX).
#pragma once

#include <string>

namespace gf {

// RAII temporary file for an atomic write: write to temp_path(), then Commit() renames it onto the
// final path. Destroyed without Commit() (an exception, an early return), it removes the temporary.
class AtomicFile {
 public:
  explicit AtomicFile(std::string final_path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::string& temp_path() const { return temp_path_; }
  const std::string& final_path() const { return final_path_; }
  // Flushes nothing itself: close any stream on temp_path() first. Throws std::runtime_error on
  // failure.
  void Commit();

 private:
  std::string final_path_;
  std::string temp_path_;
  bool committed_ = false;
};

// Writes `content` to `path` atomically (creating parent folders).
void WriteFileAtomically(const std::string& path, const std::string& content);
// Writes `content` to `path` (created or truncated), not atomically: for an AtomicFile's temporary.
// Throws std::runtime_error naming `display_path` and the system's reason (a full disk: "No space
// left on device").
void WriteWholeFile(const std::string& path,
                    const std::string& content,
                    const std::string& display_path);
std::string ReadFileToString(const std::string& path);

// Creates the folder and its parents; throws naming the path on failure.
void CreateDirectories(const std::string& path);
bool FileExists(const std::string& path);
// Lower-case extension without the dot ("obj" for "a/b.OBJ"); "" when there is none.
std::string LowerExtension(const std::string& path);

// A shipped config by name: ("grippers", "franka_panda", ".json") →
// <config dir>/grippers/franka_panda.json, where the config dir is $GRASPFLOW_CONFIG_DIR if set,
// else the source tree's configs/ (compiled in). A name that already ends in `extension` is a path
// and is returned as is.
std::string ResolveConfigFile(const std::string& folder,
                              const std::string& name_or_path,
                              const std::string& extension);

}  // namespace gf
