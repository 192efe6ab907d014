#include "core/json_utils.h"

#include "core/file_utils.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace gf {

nlohmann::json ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open file for reading");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path + ": not valid JSON (" + e.what() + ")");
  }
}

JsonObject::JsonObject(const nlohmann::json& value, std::string file, std::string where)
    : value_(&value), file_(std::move(file)), where_(std::move(where)) {
  if (!value.is_object()) {
    throw InputError(file_ + ": " + (where_.empty() ? "top level" : "field '" + where_ + "'") +
                     ": expected a JSON object");
  }
}

std::string JsonObject::FieldName(const std::string& key) const {
  return where_.empty() ? key : where_ + "." + key;
}

void JsonObject::Fail(const std::string& key, const std::string& message) const {
  throw InputError(file_ + ": field '" + FieldName(key) + "': " + message);
}

bool JsonObject::Has(const std::string& key) const { return value_->contains(key); }

const nlohmann::json& JsonObject::Get(const std::string& key) const {
  const auto it = value_->find(key);
  if (it == value_->end()) Fail(key, "missing (required)");
  return *it;
}

double JsonObject::Number(const std::string& key) const {
  const nlohmann::json& v = Get(key);
  if (!v.is_number()) Fail(key, "expected a number, got " + v.dump());
  const double x = v.get<double>();
  if (!std::isfinite(x)) Fail(key, "expected a finite number");
  return x;
}

double JsonObject::PositiveNumber(const std::string& key) const {
  const double x = Number(key);
  if (!(x > 0.0)) Fail(key, "expected a positive number, got " + Get(key).dump());
  return x;
}

int64_t JsonObject::Integer(const std::string& key) const {
  const nlohmann::json& v = Get(key);
  if (!v.is_number_integer()) Fail(key, "expected an integer, got " + v.dump());
  return v.get<int64_t>();
}

bool JsonObject::Boolean(const std::string& key) const {
  const nlohmann::json& v = Get(key);
  if (!v.is_boolean()) Fail(key, "expected true or false, got " + v.dump());
  return v.get<bool>();
}

std::string JsonObject::String(const std::string& key) const {
  const nlohmann::json& v = Get(key);
  if (!v.is_string()) Fail(key, "expected a string, got " + v.dump());
  return v.get<std::string>();
}

Eigen::Vector3d JsonObject::Vector3(const std::string& key) const {
  const nlohmann::json& v = Get(key);
  if (!v.is_array() || v.size() != 3 ||
      !std::all_of(v.begin(), v.end(), [](const nlohmann::json& x) { return x.is_number(); })) {
    Fail(key, "expected an array of 3 numbers, got " + v.dump());
  }
  Eigen::Vector3d out(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
  if (!out.allFinite()) Fail(key, "expected finite numbers");
  return out;
}

std::vector<double> JsonObject::Numbers(const std::string& key) const {
  const nlohmann::json& v = Get(key);
  if (!v.is_array()) Fail(key, "expected an array of numbers, got " + v.dump());
  std::vector<double> out;
  for (const nlohmann::json& x : v) {
    if (!x.is_number() || !std::isfinite(x.get<double>())) {
      Fail(key, "expected an array of finite numbers, got element " + x.dump());
    }
    out.push_back(x.get<double>());
  }
  return out;
}

std::vector<std::string> JsonObject::Strings(const std::string& key) const {
  const nlohmann::json& v = Get(key);
  if (!v.is_array()) Fail(key, "expected an array of strings, got " + v.dump());
  std::vector<std::string> out;
  for (const nlohmann::json& x : v) {
    if (!x.is_string()) Fail(key, "expected an array of strings, got element " + x.dump());
    out.push_back(x.get<std::string>());
  }
  return out;
}

JsonObject JsonObject::Object(const std::string& key) const {
  return JsonObject(Get(key), file_, FieldName(key));
}

std::vector<JsonObject> JsonObject::Objects(const std::string& key) const {
  const nlohmann::json& v = Get(key);
  if (!v.is_array()) Fail(key, "expected an array of objects, got " + v.dump());
  std::vector<JsonObject> out;
  for (size_t i = 0; i < v.size(); ++i) {
    out.emplace_back(v[i], file_, FieldName(key) + "[" + std::to_string(i) + "]");
  }
  return out;
}

void JsonObject::RejectUnknownKeys(const std::vector<std::string>& known) const {
  for (const auto& item : value_->items()) {
    if (std::find(known.begin(), known.end(), item.key()) == known.end()) {
      std::ostringstream valid;
      for (size_t i = 0; i < known.size(); ++i) valid << (i ? ", " : "") << known[i];
      Fail(item.key(), "unknown key (valid keys: " + valid.str() + ")");
    }
  }
}

void WriteJsonFile(const std::string& path, const nlohmann::json& value) {
  WriteFileAtomically(path, value.dump(2) + "\n");
}

}  // namespace gf
