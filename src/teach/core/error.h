// One exception type for every user-facing failure. Its message is a single line that names
// the problem (file, line, field, value); front ends print it and exit non-zero.
#pragma once

#include <stdexcept>
#include <string>

namespace teach {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace teach
