// Reading JSON files with errors that name the file, the field and what was expected.
//
// Include this only from .cc files: nlohmann/json is a large header.
#pragma once

#include "core/errors.h"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace gf {

// Parses a JSON file; throws InputError naming the file (and the parser's position) on failure.
nlohmann::json ReadJsonFile(const std::string& path);

// A view of one JSON object inside a file, for typed, checked field access. `where` is the dotted
// path of the object inside the file ("" for the root), used in error messages.
class JsonObject {
 public:
  JsonObject(const nlohmann::json& value, std::string file, std::string where = "");

  bool Has(const std::string& key) const;
  double Number(const std::string& key) const;
  double PositiveNumber(const std::string& key) const;
  int64_t Integer(const std::string& key) const;
  bool Boolean(const std::string& key) const;
  std::string String(const std::string& key) const;
  Eigen::Vector3d Vector3(const std::string& key) const;
  std::vector<std::string> Strings(const std::string& key) const;
  // An array of finite numbers.
  std::vector<double> Numbers(const std::string& key) const;
  JsonObject Object(const std::string& key) const;
  // Each element of an array of objects.
  std::vector<JsonObject> Objects(const std::string& key) const;

  // Throws if the object holds a key that is not in `known` (catches misspelt keys).
  void RejectUnknownKeys(const std::vector<std::string>& known) const;

  // "file: field 'where.key': message"
  [[noreturn]] void Fail(const std::string& key, const std::string& message) const;
  const std::string& file() const { return file_; }

 private:
  const nlohmann::json& Get(const std::string& key) const;
  std::string FieldName(const std::string& key) const;

  const nlohmann::json* value_;
  std::string file_;
  std::string where_;
};

// Writes `value` (pretty-printed) to `path` atomically: a temporary file in the same folder,
// renamed when complete.
void WriteJsonFile(const std::string& path, const nlohmann::json& value);

}  // namespace gf
