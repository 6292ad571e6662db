#include "toolframe/core/json.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"

namespace toolframe {
using nlohmann::json;

std::string JsonPointerAppend(const std::string& pointer, std::string_view token) {
  std::string out = pointer + "/";
  for (char c : token) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

namespace {

// Tracks the JSON pointer of the current position during SAX-style parsing so that duplicate keys
// can be reported where they are.
struct DuplicateKeyTracker {
  struct Level {
    bool is_object = false;
    std::set<std::string> keys;
    std::string current;  // object: the last key
    long next_index = 0;  // array: the index of the next element (current is next_index - 1)
  };
  std::vector<Level> stack;
  std::string duplicate_pointer;
  std::string duplicate_key;

  // Pointer of the container at depth `levels` (the first `levels` entries of the stack).
  // Built only when a duplicate is found: the parse of a large manifest must not pay for it.
  std::string Pointer(std::size_t levels) const {
    std::string p;
    for (std::size_t i = 0; i < levels; ++i)
      p = JsonPointerAppend(
          p, stack[i].is_object ? stack[i].current : std::to_string(stack[i].next_index - 1));
    return p;
  }
  // A value (scalar or container) starts inside the innermost container.
  void OnValueStart() {
    if (!stack.empty() && !stack.back().is_object) ++stack.back().next_index;
  }
};

// The SAX events of a document already known to parse: the tracker above, stopping at the first
// duplicate.
struct DuplicateKeySax : DuplicateKeyTracker, nlohmann::json_sax<json> {
  bool Value() {
    OnValueStart();
    return true;
  }
  bool null() override { return Value(); }
  bool boolean(bool) override { return Value(); }
  bool number_integer(json::number_integer_t) override { return Value(); }
  bool number_unsigned(json::number_unsigned_t) override { return Value(); }
  bool number_float(json::number_float_t, const json::string_t&) override { return Value(); }
  bool string(json::string_t&) override { return Value(); }
  bool binary(json::binary_t&) override { return Value(); }
  bool start_object(std::size_t) override {
    OnValueStart();
    stack.push_back({true, {}, "", 0});
    return true;
  }
  bool key(json::string_t& key) override {
    Level& level = stack.back();
    if (!level.keys.insert(key).second) {
      const std::string object_pointer = Pointer(stack.size() - 1);
      duplicate_pointer = object_pointer.empty() ? "/" : object_pointer;
      duplicate_key = key;
      return false;  // stop: the first duplicate is the one reported
    }
    level.current = key;
    return true;
  }
  bool end_object() override {
    stack.pop_back();
    return true;
  }
  bool start_array(std::size_t) override {
    OnValueStart();
    stack.push_back({false, {}, "", 0});
    return true;
  }
  bool end_array() override {
    stack.pop_back();
    return true;
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override {
    return false;  // not reached: the DOM pass has already accepted the text
  }
};

}  // namespace

json ParseJsonStrict(std::string_view text, const std::string& file) {
  bool only_space = true;
  for (char c : text) {
    if (c != ' ' && c != '\n' && c != '\r' && c != '\t') {
      only_space = false;
      break;
    }
  }
  if (only_space) throw InputError(file, "", "file is empty (expected a JSON document)");

  // Two passes: the DOM without a parser callback (nlohmann 3.11's callback parser scans the
  // parent container at every object's end, quadratic in a manifest's frames: 2.4 s for 10^5
  // frames), then a SAX pass that only tracks keys for duplicates.
  json document;
  try {
    document = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/true,
                           /*ignore_comments=*/false);
  } catch (const json::exception& e) {
    // parse_error: "[json.exception.parse_error.101] parse error at line 3, column 5: ...";
    // out_of_range.406: "number overflow parsing '1e400'" (a number beyond double range).
    std::string what = e.what();
    const auto pos = what.find("] ");
    if (pos != std::string::npos) what = what.substr(pos + 2);
    throw InputError(file, "", "invalid JSON: " + what);
  }
  DuplicateKeySax tracker;
  json::sax_parse(text.begin(), text.end(), &tracker, nlohmann::detail::input_format_t::json,
                  /*strict=*/true, /*ignore_comments=*/false);
  if (!tracker.duplicate_key.empty()) {
    throw InputError(file, tracker.duplicate_pointer == "/" ? "" : tracker.duplicate_pointer,
                     "duplicate key \"" + tracker.duplicate_key + "\" in an object");
  }
  return document;
}

json ReadJsonFile(const std::filesystem::path& path, std::uintmax_t max_bytes) {
  const std::string text = ReadFileLimited(path, max_bytes);
  return ParseJsonStrict(text, path.string());
}

JsonView::JsonView(const json& node, std::string file, std::string pointer)
    : node_(&node), file_(std::move(file)), pointer_(std::move(pointer)) {}

void JsonView::Fail(const std::string& reason) const { throw InputError(file_, pointer_, reason); }

std::string JsonView::TypeName() const { return node_->type_name(); }

bool JsonView::IsObject() const { return node_->is_object(); }
bool JsonView::IsArray() const { return node_->is_array(); }
bool JsonView::IsNull() const { return node_->is_null(); }
bool JsonView::Has(std::string_view key) const {
  return node_->is_object() && node_->contains(key);
}

JsonView JsonView::At(std::string_view key) const {
  if (!node_->is_object()) Fail("expected an object, found " + TypeName());
  const auto it = node_->find(key);
  if (it == node_->end()) {
    throw InputError(file_, JsonPointerAppend(pointer_, key), "missing required key");
  }
  return JsonView(*it, file_, JsonPointerAppend(pointer_, key));
}

std::optional<JsonView> JsonView::Find(std::string_view key) const {
  if (!node_->is_object()) Fail("expected an object, found " + TypeName());
  const auto it = node_->find(key);
  if (it == node_->end()) return std::nullopt;
  return JsonView(*it, file_, JsonPointerAppend(pointer_, key));
}

JsonView JsonView::At(std::size_t index) const {
  if (!node_->is_array()) Fail("expected an array, found " + TypeName());
  if (index >= node_->size()) Fail("array has no element " + std::to_string(index));
  return JsonView((*node_)[index], file_, JsonPointerAppend(pointer_, std::to_string(index)));
}

std::size_t JsonView::Size() const {
  if (!node_->is_array() && !node_->is_object()) {
    Fail("expected an array or object, found " + TypeName());
  }
  return node_->size();
}

std::vector<std::string> JsonView::Keys() const {
  if (!node_->is_object()) Fail("expected an object, found " + TypeName());
  std::vector<std::string> keys;
  for (auto it = node_->begin(); it != node_->end(); ++it) keys.push_back(it.key());
  return keys;
}

std::string JsonView::String() const {
  if (!node_->is_string()) Fail("expected a string, found " + TypeName());
  return node_->get<std::string>();
}

std::string JsonView::NonEmptyString() const {
  std::string s = String();
  if (s.empty()) Fail("must not be an empty string");
  return s;
}

bool JsonView::Bool() const {
  if (!node_->is_boolean()) Fail("expected true or false, found " + TypeName());
  return node_->get<bool>();
}

double JsonView::Number() const {
  if (!node_->is_number()) Fail("expected a number, found " + TypeName());
  const double v = node_->get<double>();
  if (!std::isfinite(v)) Fail("number is not finite");
  return v;
}

double JsonView::PositiveNumber() const {
  const double v = Number();
  if (!(v > 0.0)) Fail("must be > 0, found " + node_->dump());
  return v;
}

std::int64_t JsonView::Integer() const {
  if (node_->is_number_integer()) return node_->get<std::int64_t>();
  if (node_->is_number_float()) {
    const double v = node_->get<double>();
    if (std::isfinite(v) && std::floor(v) == v && std::fabs(v) < 9.0e18) {
      return static_cast<std::int64_t>(v);
    }
  }
  Fail("expected an integer, found " + (node_->is_number() ? node_->dump() : TypeName()));
}

std::vector<double> JsonView::Numbers(std::optional<std::size_t> count) const {
  if (!node_->is_array()) Fail("expected an array of numbers, found " + TypeName());
  if (count && node_->size() != *count) {
    Fail("expected " + std::to_string(*count) + " numbers, found " + std::to_string(node_->size()));
  }
  std::vector<double> values;
  values.reserve(node_->size());
  // The elements are read directly; a view (file and pointer strings) is built only for the one
  // that fails, which keeps a manifest's matrices and tactile readings cheap to read.
  for (std::size_t i = 0; i < node_->size(); ++i) {
    const json& e = (*node_)[i];
    const double v = e.is_number() ? e.get<double>() : 0.0;
    if (!e.is_number() || !std::isfinite(v)) At(i).Number();  // throws with the element's pointer
    values.push_back(v);
  }
  return values;
}

Eigen::Vector3d JsonView::Vector3() const {
  const std::vector<double> v = Numbers(3);
  return {v[0], v[1], v[2]};
}

Eigen::Matrix4d JsonView::Matrix4RowMajor() const {
  const std::vector<double> v = Numbers(16);
  Eigen::Matrix4d m;
  for (std::size_t i = 0; i < 16; ++i) m(static_cast<int>(i / 4), static_cast<int>(i % 4)) = v[i];
  return m;
}

Rigid3 JsonView::RigidTransform() const {
  const Eigen::Matrix4d m = Matrix4RowMajor();
  if (const auto why = CheckRigid(m)) Fail("not a rigid transform: " + *why);
  return Rigid3::FromMatrix(m);
}

Eigen::Vector3d JsonView::UnitVector3(double tolerance) const {
  Eigen::Vector3d v = Vector3();
  if (!(std::fabs(v.norm() - 1.0) <= tolerance)) {
    char text[96];
    std::snprintf(text, sizeof(text), "must be a unit vector (|v| = %.9g, tolerance %.1g)",
                  v.norm(), tolerance);
    Fail(text);
  }
  return v;
}

void ForEachJsonLine(const std::filesystem::path& path,
                     const std::function<void(const nlohmann::json&, std::size_t)>& fn) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), "", "cannot open");
  std::string text;
  std::size_t line = 0;
  while (std::getline(in, text)) {
    ++line;
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
      throw InputError(path.string(), "line " + std::to_string(line),
                       std::string("not JSON: ") + e.what());
    }
    fn(j, line);
  }
}

}  // namespace toolframe
