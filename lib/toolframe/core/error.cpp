#include "toolframe/core/error.h"

namespace toolframe {
namespace {

std::string OneLine(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

std::string FormatInputError(const std::string& file, const std::string& pointer,
                             const std::string& reason) {
  std::string line = OneLine(file) + ": ";
  if (!pointer.empty()) line += OneLine(pointer) + ": ";
  return line + OneLine(reason);
}

InputError::InputError(std::string file, std::string pointer, std::string reason)
    : std::runtime_error(FormatInputError(file, pointer, reason)),
      file_(std::move(file)),
      pointer_(std::move(pointer)),
      reason_(std::move(reason)) {}

}  // namespace toolframe
