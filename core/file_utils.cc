#include "core/file_utils.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace gf {
namespace fs = std::filesystem;

namespace {

// This machine's name, reduced to characters safe in a file name ("host" if it has none).
std::string HostTag() {
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) != 0 || name[0] == '\0') return "host";
  std::string tag;
  for (const char* c = name; *c != '\0'; ++c) {
    tag += std::isalnum(static_cast<unsigned char>(*c)) || *c == '-' ? *c : '_';
  }
  return tag;
}

// Unique per machine, process and call, so concurrent writers of one path never share a
// temporary: the tasks of a Slurm array on several nodes of a shared file system can have the same
// pid, and each writes its stage's options file into the same output folder.
std::string MakeTempPath(const std::string& final_path) {
  static std::atomic<unsigned> counter{0};
  const fs::path p(final_path);
  return (p.parent_path() / ("." + p.filename().string() + ".tmp." + HostTag() + "." +
                             std::to_string(getpid()) + "." + std::to_string(counter++)))
      .string();
}

}  // namespace

AtomicFile::AtomicFile(std::string final_path)
    : final_path_(std::move(final_path)), temp_path_(MakeTempPath(final_path_)) {
  const fs::path parent = fs::path(final_path_).parent_path();
  if (!parent.empty()) CreateDirectories(parent.string());
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ignored;
    fs::remove(temp_path_, ignored);
  }
}

void AtomicFile::Commit() {
  std::error_code error;
  fs::rename(temp_path_, final_path_, error);
  if (error) {
    throw std::runtime_error(final_path_ + ": cannot move the finished file into place (" +
                             error.message() + ")");
  }
  committed_ = true;
}

void WriteWholeFile(const std::string& path,
                    const std::string& content,
                    const std::string& display_path) {
  const auto fail = [&](const char* what) {
    throw std::runtime_error(display_path + ": " + what + " (" + std::strerror(errno) + ")");
  };
  std::FILE* out = std::fopen(path.c_str(), "wb");
  if (out == nullptr) fail("cannot create the file");
  const size_t written = std::fwrite(content.data(), 1, content.size(), out);
  const int write_errno = errno;
  // fclose flushes what fwrite buffered: a full disk may only show here.
  if (std::fclose(out) != 0 || written != content.size()) {
    if (written != content.size()) errno = write_errno;
    fail("write failed");
  }
}

void WriteFileAtomically(const std::string& path, const std::string& content) {
  AtomicFile file(path);
  WriteWholeFile(file.temp_path(), content, path);
  file.Commit();
}

std::string ReadFileToString(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw std::runtime_error(path + ": cannot open file for reading (" + std::strerror(errno) +
                             ")");
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

void CreateDirectories(const std::string& path) {
  std::error_code error;
  fs::create_directories(path, error);
  if (error) throw std::runtime_error(path + ": cannot create folder (" + error.message() + ")");
}

bool FileExists(const std::string& path) { return fs::exists(path); }

std::string LowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) {
    return static_cast<char>(std::tolower(c));
  });
  return ext;
}

std::string ResolveConfigFile(const std::string& folder,
                              const std::string& name_or_path,
                              const std::string& extension) {
  const bool is_path =
      name_or_path.size() > extension.size() &&
      name_or_path.compare(name_or_path.size() - extension.size(), extension.size(), extension) ==
          0;
  if (is_path) return name_or_path;
  const char* env = std::getenv("GRASPFLOW_CONFIG_DIR");
  const std::string dir = env != nullptr && *env != '\0' ? env : GF_CONFIG_DIR;
  return dir + "/" + folder + "/" + name_or_path + extension;
}

}  // namespace gf
