// Strict reading of JSON input with errors that name the file and the JSON pointer of the bad
// field. Only nlohmann/json_fwd.hpp here: the full header stays in the .cpp files that build
// documents.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "toolframe/core/rigid3.h"

namespace toolframe {

// Largest JSON document toolframe parses (manifests, truth, tool files): 64 MiB. A manifest of 100
// 000 frames with poses is about 40 MB; anything larger is refused before it is read
// (docs/dataset-format.md).
inline constexpr std::uintmax_t kMaxJsonBytes = 64ull << 20;

// Parses `text` as one JSON document. Rejects syntax errors (with line and column), duplicate keys
// in an object (ambiguous: RFC 8259 leaves them undefined) and an empty document. `file` names the
// source in errors.
nlohmann::json ParseJsonStrict(std::string_view text, const std::string& file);

// Reads and parses a file with ParseJsonStrict, refusing files over `max_bytes`.
nlohmann::json ReadJsonFile(const std::filesystem::path& path,
                            std::uintmax_t max_bytes = kMaxJsonBytes);

// Appends one escaped reference token to a JSON pointer (RFC 6901: "~" -> "~0", "/" -> "~1").
std::string JsonPointerAppend(const std::string& pointer, std::string_view token);

// JSON Lines (one value per line, blank lines skipped): `fn(value, line_number)` for each, in
// order. Throws InputError(path, "", "cannot open") or (path, "line N", "not JSON: ...").
void ForEachJsonLine(const std::filesystem::path& path,
                     const std::function<void(const nlohmann::json&, std::size_t)>& fn);

// A read-only view of one node in a parsed document that knows where it is: file and JSON pointer.
// Every accessor checks the type and throws InputError(file, pointer, reason) on a mismatch, so
// code reading a schema is a straight line of calls. The document must outlive the view.
class JsonView {
 public:
  JsonView(const nlohmann::json& node, std::string file, std::string pointer = "");

  const nlohmann::json& node() const { return *node_; }
  const std::string& file() const { return file_; }
  const std::string& pointer() const { return pointer_; }

  bool IsObject() const;
  bool IsArray() const;
  bool IsNull() const;
  bool Has(std::string_view key) const;  // object with that key (false for non-objects)

  // Object member; throws "missing required key" when absent, "expected an object" on other types.
  JsonView At(std::string_view key) const;
  // Object member or nullopt when absent (a JSON null counts as present).
  std::optional<JsonView> Find(std::string_view key) const;
  // Array element i. Throws when not an array or out of range.
  JsonView At(std::size_t index) const;
  std::size_t Size() const;  // array or object size; throws for scalars
  std::vector<std::string> Keys()
      const;  // object keys, sorted (nlohmann::json keeps objects sorted)

  std::string String() const;  // a JSON string
  std::string NonEmptyString() const;
  bool Bool() const;
  double Number() const;          // any finite number
  double PositiveNumber() const;  // finite and > 0
  std::int64_t Integer() const;   // an integer-valued number
  std::vector<double> Numbers(std::optional<std::size_t> count = std::nullopt) const;
  Eigen::Vector3d Vector3() const;
  // 16 numbers, row-major, as a 4x4 matrix. Only shape and finiteness are checked here; rigidity is
  // checked by callers with CheckRigid so the reason can say how far from rigid it is.
  Eigen::Matrix4d Matrix4RowMajor() const;
  // 16 numbers, row-major, that CheckRigid accepts (tolerance kRigidTolerance); the reason says how
  // far from rigid the matrix is.
  Rigid3 RigidTransform() const;
  // Three numbers of norm 1 within `tolerance`.
  Eigen::Vector3d UnitVector3(double tolerance = 1e-6) const;

  // Throws InputError at this node.
  [[noreturn]] void Fail(const std::string& reason) const;

 private:
  std::string TypeName() const;
  const nlohmann::json* node_;
  std::string file_;
  std::string pointer_;
};

}  // namespace toolframe
