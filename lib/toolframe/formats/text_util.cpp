#include "toolframe/formats/text_util.h"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "toolframe/core/error.h"
#include "toolframe/core/numbers.h"
#include "toolframe/core/version.h"
#include "toolframe/formats/formats.h"

namespace toolframe::formats::internal {
namespace {

bool IsIdentifierChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '$';
}

char Lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

}  // namespace

std::string Fixed(double value, int decimals) { return FormatFixed(value, decimals); }

std::string Shortest(double value) {
  std::array<char, 64> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  std::string text(buffer.data(), result.ptr);
  return text == "-0" ? "0" : text;
}

namespace {
// Text from the tool file inside a comment line: control characters (a newline would end the
// comment) become '?'.
std::string OneLine(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  }
  return out;
}
}  // namespace

std::string HeaderComment(const tool::ToolFrame& tool_in, std::string_view prefix,
                          const std::vector<std::string>& convention_lines) {
  tool::ToolFrame tool = tool_in;
  for (std::string* s : {&tool.name, &tool.parent_frame, &tool.child_frame, &tool.provenance.method,
                         &tool.quality.reason}) {
    *s = OneLine(*s);
  }
  if (tool.grasp) *tool.grasp = OneLine(*tool.grasp);
  std::ostringstream out;
  const std::string p(prefix);
  out << p << "toolframe " << ToolkitVersion() << ": tool \"" << tool.name << "\"";
  if (tool.grasp) out << " (grasp " << *tool.grasp << ")";
  out << ", " << tool.parent_frame << " <- " << tool.child_frame << "\n";
  out << p << "measured by " << (tool.provenance.method.empty() ? "?" : tool.provenance.method);
  if (!tool.provenance.created_utc.empty()) out << " on " << tool.provenance.created_utc;
  out << "; " << (tool.quality.usable ? "usable" : "NOT usable: " + tool.quality.reason);
  if (tool.quality.residual_rms_m) {
    out << "; residual RMS " << Fixed(*tool.quality.residual_rms_m * kMmPerM, 3) << " mm";
  }
  out << "\n";
  for (const std::string& line : convention_lines) out << p << line << "\n";
  return out.str();
}

Eigen::Vector3d EulerDeg(EulerConvention convention, const Eigen::Matrix3d& rotation) {
  return EulerFromMatrix(convention, rotation) * kDegPerRad;
}

Eigen::Matrix3d MatrixFromEulerDeg(EulerConvention convention, const Eigen::Vector3d& angles_deg) {
  return MatrixFromEuler(convention, angles_deg / kDegPerRad);
}

std::string Location(std::string_view text, std::size_t offset) {
  std::size_t line = 1;
  std::size_t column = 1;
  for (std::size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

std::optional<double> ParseNumber(std::string_view token) {
  if (token.empty()) return std::nullopt;
  std::size_t i = 0;
  bool negative = false;
  if (token[0] == '+' || token[0] == '-') {
    negative = token[0] == '-';
    i = 1;
  }
  // Shape: digits [. digits] | . digits, then [e|E [sign] digits]. Checked here because
  // from_chars also takes "inf" and "nan".
  std::size_t j = i;
  std::size_t digits = 0;
  while (j < token.size() && token[j] >= '0' && token[j] <= '9') ++j, ++digits;
  if (j < token.size() && token[j] == '.') {
    ++j;
    while (j < token.size() && token[j] >= '0' && token[j] <= '9') ++j, ++digits;
  }
  if (digits == 0) return std::nullopt;
  if (j < token.size() && (token[j] == 'e' || token[j] == 'E')) {
    ++j;
    if (j < token.size() && (token[j] == '+' || token[j] == '-')) ++j;
    std::size_t exponent_digits = 0;
    while (j < token.size() && token[j] >= '0' && token[j] <= '9') ++j, ++exponent_digits;
    if (exponent_digits == 0) return std::nullopt;
  }
  if (j != token.size()) return std::nullopt;
  // from_chars needs a digit before the point ("0." is fine, ".2" is not portable): prepend one.
  std::string text = "0" + std::string(token.substr(i));
  double value = 0.0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size() ||
      !std::isfinite(value)) {
    return std::nullopt;
  }
  return negative ? -value : value;
}

std::string BlankLineComments(std::string_view text, std::string_view marker, char quote) {
  std::string out(text);
  bool in_string = false;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out[i] == '\n') {
      in_string = false;  // no literal spans lines in these formats
      continue;
    }
    if (quote != 0 && out[i] == quote) {
      in_string = !in_string;
      continue;
    }
    if (!in_string && out.compare(i, marker.size(), marker) == 0) {
      while (i < out.size() && out[i] != '\n') out[i++] = ' ';
      --i;
    }
  }
  return out;
}

void Scanner::SkipSpace() {
  while (!AtEnd() && (text_[pos_] == ' ' || text_[pos_] == '\t' || text_[pos_] == '\n' ||
                      text_[pos_] == '\r')) {
    ++pos_;
  }
}

bool Scanner::Accept(char c) {
  SkipSpace();
  if (Peek() != c || AtEnd()) return false;
  ++pos_;
  return true;
}

void Scanner::Expect(char c, std::string_view context) {
  if (!Accept(c)) {
    std::string found = AtEnd() ? "end of file" : "'" + std::string(1, Peek()) + "'";
    Fail("expected '" + std::string(1, c) + "' " + std::string(context) + ", found " + found);
  }
}

bool Scanner::AcceptWord(std::string_view word, bool ignore_case) {
  SkipSpace();
  if (pos_ + word.size() > text_.size()) return false;
  for (std::size_t i = 0; i < word.size(); ++i) {
    const char a = text_[pos_ + i];
    if (ignore_case ? Lower(a) != Lower(word[i]) : a != word[i]) return false;
  }
  if (pos_ + word.size() < text_.size() && IsIdentifierChar(text_[pos_ + word.size()])) {
    return false;
  }
  pos_ += word.size();
  return true;
}

std::string Scanner::Identifier(std::string_view context) {
  SkipSpace();
  const std::size_t start = pos_;
  if (AtEnd() || !(IsIdentifierChar(Peek()) && !(Peek() >= '0' && Peek() <= '9'))) {
    Fail("expected a name " + std::string(context));
  }
  while (!AtEnd() && IsIdentifierChar(Peek())) ++pos_;
  return std::string(text_.substr(start, pos_ - start));
}

double Scanner::Number(std::string_view context) {
  SkipSpace();
  const std::size_t start = pos_;
  while (!AtEnd()) {
    const char c = Peek();
    const bool exponent_sign =
        (c == '+' || c == '-') && pos_ > start && (Lower(text_[pos_ - 1]) == 'e');
    if ((c >= '0' && c <= '9') || c == '.' || c == 'e' || c == 'E' ||
        ((c == '+' || c == '-') && (pos_ == start || exponent_sign))) {
      ++pos_;
    } else {
      break;
    }
  }
  const std::optional<double> value = ParseNumber(text_.substr(start, pos_ - start));
  if (!value) {
    std::size_t end = start;
    while (end < text_.size() && end - start < 20 && text_[end] != ',' && text_[end] != '\n' &&
           text_[end] != ']' && text_[end] != '}' && text_[end] != ')' && text_[end] != ' ') {
      ++end;
    }
    FailAt(start, "expected a number " + std::string(context) + ", found '" +
                      std::string(text_.substr(start, end - start)) + "'");
  }
  return *value;
}

std::string Scanner::QuotedString(char quote, std::string_view context) {
  SkipSpace();
  if (Peek() != quote) Fail("expected a quoted string " + std::string(context));
  const std::size_t start = ++pos_;
  while (!AtEnd() && Peek() != quote && Peek() != '\n') ++pos_;
  if (Peek() != quote) FailAt(start - 1, "unterminated string " + std::string(context));
  std::string value(text_.substr(start, pos_ - start));
  ++pos_;
  return value;
}

void Scanner::Fail(const std::string& reason) const { FailAt(pos_, reason); }

void Scanner::FailAt(std::size_t offset, const std::string& reason) const {
  throw InputError(file_, Location(text_, offset), reason);
}

std::size_t FindNoCase(std::string_view text, std::string_view needle, std::size_t from) {
  if (needle.empty() || needle.size() > text.size()) return std::string_view::npos;
  for (std::size_t i = from; i + needle.size() <= text.size(); ++i) {
    std::size_t k = 0;
    while (k < needle.size() && Lower(text[i + k]) == Lower(needle[k])) ++k;
    if (k == needle.size()) return i;
  }
  return std::string_view::npos;
}

std::string SanitizeIdentifier(std::string_view name, std::size_t max_length,
                               std::string_view prefix) {
  std::string out;
  for (char c : name) {
    out += (IsIdentifierChar(c) && c != '$') ? c : '_';
  }
  if (out.empty() || !((out[0] >= 'a' && out[0] <= 'z') || (out[0] >= 'A' && out[0] <= 'Z'))) {
    out = std::string(prefix) + out;
  }
  if (out.size() > max_length) out.resize(max_length);
  return out;
}

bool IsIdentifier(std::string_view name, std::size_t max_length) {
  if (name.empty() || name.size() > max_length) return false;
  if (!((name[0] >= 'a' && name[0] <= 'z') || (name[0] >= 'A' && name[0] <= 'Z'))) return false;
  for (char c : name) {
    if (!IsIdentifierChar(c) || c == '$') return false;
  }
  return true;
}

std::string ChooseName(const std::string& requested, const std::string& fallback,
                       std::string_view what, bool (*valid)(std::string_view),
                       std::string (*sanitize)(std::string_view),
                       std::vector<std::string>* warnings) {
  if (!requested.empty()) {
    if (!valid(requested)) {
      throw ExportError("--name \"" + requested + "\" is not a valid " + std::string(what));
    }
    return requested;
  }
  std::string name = sanitize(fallback);
  if (name != fallback) {
    warnings->push_back("tool name \"" + fallback + "\" is not a valid " + std::string(what) +
                        ": written as \"" + name + "\" (choose one with --name)");
  }
  return name;
}

FrameNames FramesFor(const tool::ToolFrame& tool, const ExportOptions& options) {
  return {options.parent_frame.empty() ? tool.parent_frame : options.parent_frame,
          options.child_frame.empty() ? tool.child_frame : options.child_frame};
}

Eigen::Vector3d CogOrDefault(const std::optional<Eigen::Vector3d>& cog_in_parent_m,
                             const Rigid3& parent_from_child) {
  return cog_in_parent_m ? *cog_in_parent_m : Eigen::Vector3d(0.5 * parent_from_child.translation);
}

}  // namespace toolframe::formats::internal
