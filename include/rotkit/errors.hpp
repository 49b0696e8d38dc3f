#pragma once
// rotkit — the one exception type of the library.
//
// Malformed arguments (non-finite numbers, zero vectors, a matrix that is not a
// rotation, mismatched sizes, a representation that cannot express the
// rotation) throw rotkit::invalid_input with a message that says what was
// wrong. Data that merely holds no answer (too few segments, no peak) is not an
// exception: the estimators report it in a status field instead.

#include <stdexcept>
#include <string>

namespace rotkit {

/// Thrown for malformed arguments; `what()` names the function and the fault.
class invalid_input : public std::invalid_argument {
 public:
  explicit invalid_input(const std::string& what) : std::invalid_argument("rotkit: " + what) {}
};

}  // namespace rotkit
