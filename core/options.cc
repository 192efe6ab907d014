#include "core/options.h"

#include "core/json_utils.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace gf {
namespace {

std::vector<std::string> SplitCommas(const std::string& text) {
  std::vector<std::string> parts;
  if (text.empty()) return parts;
  std::stringstream stream(text);
  std::string part;
  while (std::getline(stream, part, ',')) parts.push_back(part);
  return parts;
}

[[noreturn]] void BadValue(const std::string& name, const std::string& text, const char* expected) {
  throw OptionError("option '" + name + "': expected " + expected + ", got '" + text + "'");
}

template <typename T>
T ParseInteger(const std::string& name, const std::string& text) {
  errno = 0;
  char* end = nullptr;
  if constexpr (std::is_same_v<T, uint64_t>) {
    if (!text.empty() && text[0] == '-') BadValue(name, text, "a non-negative integer");
    const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || errno) BadValue(name, text, "a non-negative integer");
    return v;
  } else {
    const long long v = std::strtoll(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || errno) BadValue(name, text, "an integer");
    if constexpr (std::is_same_v<T, int>) {
      if (v < INT32_MIN || v > INT32_MAX) BadValue(name, text, "a 32-bit integer");
    }
    return static_cast<T>(v);
  }
}

struct ToText {
  std::string operator()(const bool* v) const { return *v ? "true" : "false"; }
  std::string operator()(const int* v) const { return std::to_string(*v); }
  std::string operator()(const int64_t* v) const { return std::to_string(*v); }
  std::string operator()(const uint64_t* v) const { return std::to_string(*v); }
  std::string operator()(const double* v) const {
    std::ostringstream out;
    out.precision(17);
    out << *v;
    return out.str();
  }
  std::string operator()(const std::string* v) const { return *v; }
  std::string operator()(const std::vector<std::string>* v) const {
    std::string out;
    for (size_t i = 0; i < v->size(); ++i) out += (i ? "," : "") + (*v)[i];
    return out;
  }
};

}  // namespace

void CheckOption(bool ok, const std::string& field, const std::string& expected) {
  if (!ok) throw OptionError("option '" + field + "': expected " + expected);
}

OptionRegistry::OptionRegistry(std::string program, std::string summary)
    : program_(std::move(program)), summary_(std::move(summary)) {}

void OptionRegistry::AddEntry(const std::string& name, Target target, const std::string& help) {
  if (Find(name) != nullptr) throw std::logic_error("option '" + name + "' registered twice");
  entries_.push_back({name, help, target, std::visit(ToText{}, target)});
}

void OptionRegistry::Add(const std::string& n, bool* v, const std::string& h) { AddEntry(n, v, h); }
void OptionRegistry::Add(const std::string& n, int* v, const std::string& h) { AddEntry(n, v, h); }
void OptionRegistry::Add(const std::string& n, int64_t* v, const std::string& h) {
  AddEntry(n, v, h);
}
void OptionRegistry::Add(const std::string& n, uint64_t* v, const std::string& h) {
  AddEntry(n, v, h);
}
void OptionRegistry::Add(const std::string& n, double* v, const std::string& h) {
  AddEntry(n, v, h);
}
void OptionRegistry::Add(const std::string& n, std::string* v, const std::string& h) {
  AddEntry(n, v, h);
}
void OptionRegistry::Add(const std::string& n, std::vector<std::string>* v, const std::string& h) {
  AddEntry(n, v, h);
}

const OptionRegistry::Entry* OptionRegistry::Find(const std::string& name) const {
  for (const Entry& e : entries_) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

void OptionRegistry::Set(const std::string& name, const std::string& text) {
  const Entry* entry = Find(name);
  if (entry == nullptr) {
    throw OptionError("unknown option '--" + name + "' (see --help)");
  }
  std::visit(
      [&](auto* target) {
        using T = std::remove_pointer_t<decltype(target)>;
        if constexpr (std::is_same_v<T, bool>) {
          if (text == "true" || text == "1") {
            *target = true;
          } else if (text == "false" || text == "0") {
            *target = false;
          } else {
            BadValue(name, text, "true or false");
          }
        } else if constexpr (std::is_same_v<T, double>) {
          char* end = nullptr;
          const double v = std::strtod(text.c_str(), &end);
          if (text.empty() || *end != '\0' || !std::isfinite(v)) BadValue(name, text, "a number");
          *target = v;
        } else if constexpr (std::is_same_v<T, std::string>) {
          *target = text;
        } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
          *target = SplitCommas(text);
        } else {
          *target = ParseInteger<T>(name, text);
        }
      },
      entry->target);
}

OptionRegistry::ParseResult OptionRegistry::Parse(int argc, const char* const* argv, int first) {
  std::vector<std::string> args(argv + first, argv + argc);
  for (const std::string& a : args) {
    if (a == "--help" || a == "-h") return ParseResult::kHelp;
  }
  // The config file first, so flags on the command line override it wherever they stand.
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--config") {
      if (i + 1 >= args.size()) throw OptionError("option '--config': expected a JSON file path");
      LoadJsonFile(args[i + 1]);
    } else if (args[i].rfind("--config=", 0) == 0) {
      LoadJsonFile(args[i].substr(9));
    }
  }
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg.rfind("--", 0) != 0) {
      throw OptionError("unexpected argument '" + arg + "' (options are --name value; see --help)");
    }
    const size_t eq = arg.find('=');
    const std::string name = arg.substr(2, eq == std::string::npos ? std::string::npos : eq - 2);
    if (name == "config") {
      if (eq == std::string::npos) ++i;
      continue;
    }
    const Entry* entry = Find(name);
    if (entry == nullptr) throw OptionError("unknown option '--" + name + "' (see --help)");
    if (eq != std::string::npos) {
      Set(name, arg.substr(eq + 1));
    } else if (std::holds_alternative<bool*>(entry->target)) {
      // "--flag" alone means true; "--flag false" is accepted too, as users write it.
      const bool has_value =
          i + 1 < args.size() && (args[i + 1] == "true" || args[i + 1] == "false" ||
                                  args[i + 1] == "1" || args[i + 1] == "0");
      Set(name, has_value ? args[++i] : "true");
    } else {
      if (i + 1 >= args.size()) throw OptionError("option '--" + name + "': missing value");
      Set(name, args[++i]);
    }
  }
  return ParseResult::kRun;
}

void OptionRegistry::LoadJsonFile(const std::string& path) {
  nlohmann::json json;
  try {
    json = ReadJsonFile(path);
  } catch (const InputError& e) {
    throw OptionError(e.what());
  }
  ApplyJson(json, path);
}

void OptionRegistry::LoadJsonText(const std::string& text, const std::string& where) {
  const nlohmann::json json = nlohmann::json::parse(text, nullptr, false);
  if (json.is_discarded()) throw OptionError(where + ": options are not valid JSON");
  ApplyJson(json, where);
}

void OptionRegistry::ApplyJson(const nlohmann::json& json, const std::string& path) {
  if (!json.is_object()) throw OptionError(path + ": expected a JSON object of option values");
  for (const auto& item : json.items()) {
    const Entry* entry = Find(item.key());
    if (entry == nullptr) {
      throw OptionError(path + ": unknown option key '" + item.key() + "' (see --help)");
    }
    const nlohmann::json& v = item.value();
    std::string text;
    if (v.is_string()) {
      text = v.get<std::string>();
    } else if (v.is_array()) {
      for (size_t i = 0; i < v.size(); ++i) {
        if (!v[i].is_string()) {
          throw OptionError(path + ": key '" + item.key() + "': expected an array of strings");
        }
        text += (i ? "," : "") + v[i].get<std::string>();
      }
    } else {
      text = v.dump();
    }
    try {
      Set(item.key(), text);
    } catch (const OptionError& e) {
      throw OptionError(path + ": " + e.what());
    }
  }
}

std::string OptionRegistry::Help() const {
  std::ostringstream out;
  if (!program_.empty())
    out << "Usage: " << program_ << " [--config FILE.json] [--name value ...]\n";
  if (!summary_.empty()) out << "\n" << summary_ << "\n";
  out << "\nOptions (defaults in brackets; the same names are the keys of a --config JSON file):\n";
  for (const Entry& e : entries_) {
    out << "  --" << e.name << " [" << e.default_text << "]\n      " << e.help << "\n";
  }
  out << "  --config FILE\n      JSON object of option values, applied before the command line\n"
      << "  --help\n      this text\n";
  return out.str();
}

std::string OptionRegistry::ToJsonString() const {
  nlohmann::ordered_json json = nlohmann::ordered_json::object();
  for (const Entry& e : entries_) {
    std::visit([&](auto* target) { json[e.name] = *target; }, e.target);
  }
  return json.dump(2) + "\n";
}

}  // namespace gf
