// Errors of the second tier (conventions.md #5): bad input. A file, a field inside it and the
// reason. Bad options are validation messages (Options::Validate), broken invariants are asserts.
#pragma once

#include <stdexcept>
#include <string>

namespace toolframe {

// Thrown for unreadable or invalid input. `file` is the path as the user gave it (or derived from
// it), `pointer` a JSON pointer (RFC 6901) into that file, or empty when the whole file is at
// fault, or another locator for non-JSON files ("K1" in a calibration file, "line 7" in a PCD
// header).
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, std::string pointer, std::string reason);

  const std::string& file() const { return file_; }
  const std::string& pointer() const { return pointer_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string file_;
  std::string pointer_;
  std::string reason_;
};

// "FILE: POINTER: REASON", or "FILE: REASON" without a pointer. One line: newlines in parts are
// escaped.
std::string FormatInputError(const std::string& file, const std::string& pointer,
                             const std::string& reason);

}  // namespace toolframe
