// Options: one struct per component, registered by name for the command line and JSON config files.
//
// A component's XxxOptions struct holds its defaults in-class, has `void Check() const` (throws
// OptionError naming the bad field) and `void Register(OptionRegistry*)`, which maps each field to
// a name. The same names work as `--name value` on the command line and as keys in a `--config`
// JSON file; unknown names are rejected in both. Every stage writes the options it used next to its
// output (OptionsToJson).
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace gf {

class OptionError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Throws OptionError("option 'field': expected <expected>") unless `ok`.
void CheckOption(bool ok, const std::string& field, const std::string& expected);

class OptionRegistry {
 public:
  explicit OptionRegistry(std::string program = "", std::string summary = "");

  // Registers a field. `name` is the CLI flag without "--" and the JSON key.
  void Add(const std::string& name, bool* value, const std::string& help);
  void Add(const std::string& name, int* value, const std::string& help);
  void Add(const std::string& name, int64_t* value, const std::string& help);
  void Add(const std::string& name, uint64_t* value, const std::string& help);
  void Add(const std::string& name, double* value, const std::string& help);
  void Add(const std::string& name, std::string* value, const std::string& help);
  // Comma-separated on the command line, an array of strings in JSON.
  void Add(const std::string& name, std::vector<std::string>* value, const std::string& help);

  enum class ParseResult { kRun, kHelp };
  // Parses argv[first..argc): `--config FILE` is applied first, then every `--name value`,
  // `--name=value` or bare `--flag` (booleans) in order. Throws OptionError on an unknown name, a
  // missing or malformed value, or a positional argument.
  ParseResult Parse(int argc, const char* const* argv, int first = 1);
  // Applies the keys of a JSON object file; throws OptionError naming the file and key.
  void LoadJsonFile(const std::string& path);
  // The same for JSON text (e.g. the options stored inside an output file); `where` names it.
  void LoadJsonText(const std::string& text, const std::string& where);
  void Set(const std::string& name, const std::string& text);

  std::string Help() const;
  // The current values of every registered field, as a pretty JSON object.
  std::string ToJsonString() const;

 private:
  using Target = std::
      variant<bool*, int*, int64_t*, uint64_t*, double*, std::string*, std::vector<std::string>*>;
  struct Entry {
    std::string name;
    std::string help;
    Target target;
    std::string default_text;
  };
  void AddEntry(const std::string& name, Target target, const std::string& help);
  void ApplyJson(const nlohmann::json& json, const std::string& where);
  const Entry* Find(const std::string& name) const;

  std::string program_;
  std::string summary_;
  std::vector<Entry> entries_;
};

// JSON text of an options struct's fields (via its Register method).
template <typename Options>
std::string OptionsToJson(const Options& options) {
  Options copy = options;
  OptionRegistry registry;
  copy.Register(&registry);
  return registry.ToJsonString();
}

}  // namespace gf
