// The toolchain's exception for bad input files.
#pragma once

#include <stdexcept>

namespace gf {

// Thrown for malformed input files; what() names the file, the field and what was expected
// ("objects/manifest.json: field 'objects[3].mass': expected a positive number, got -1").
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace gf
