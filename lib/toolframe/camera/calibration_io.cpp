#include "toolframe/camera/calibration_io.h"

#include <Eigen/Core>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <exception>
#include <opencv2/core.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "toolframe/camera/opencv_convert.h"
#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"
#include "toolframe/core/rigid3.h"

namespace toolframe::camera {
namespace {
using internal::DistortionToCv;
using internal::OneLine;
using internal::ToCv;

// The text is checked against the YAML subset below before OpenCV parses it, because OpenCV
// 4.6's YAML parser is not safe on arbitrary input. Measured (fuzzing and by hand): it loops
// forever after a document end marker ("...\n-\n "), on content after "---", on an alias
// ("*a--"), on some "!!binary" values and after a stray "]"; it overflows the stack on deep
// nesting (100 000 '[') and throws std::bad_alloc on very long lines; and it reads bytes above
// 0x7F as blanks. The subset is what cv::FileStorage writes for calibrations (plus comments and
// quoted strings), so every file OpenCV writes for a calibration passes.
constexpr std::size_t kMaxLineChars = 4096;
constexpr std::size_t kMaxIndentChars = 256;

// A one-line reason from an OpenCV exception. Parse errors carry "(LINE): message" in `func`.
std::string CvReason(const cv::Exception& e) {
  if (e.code == cv::Error::StsParseError) {
    const std::string& where = e.func;
    const std::size_t close = where.find("): ");
    if (!where.empty() && where.front() == '(' && close != std::string::npos) {
      return "YAML syntax error at line " + where.substr(1, close - 1) + ": " +
             OneLine(where.substr(close + 3));
    }
    return "YAML syntax error: " + OneLine(where + " " + e.err);
  }
  return "OpenCV cannot read it: " + OneLine(e.err + " in " + e.func);
}

std::string Num(double v) {
  std::ostringstream out;
  out.precision(10);
  out << v;
  return out.str();
}

// The accepted subset, line by line (ASCII, no tabs):
//   line 1      %YAML:1.0 (or %YAML 1.x)
//   line 2      optionally ---
//   then        blank | # comment | INDENT KEY ':' [VALUE] [# comment] | a continuation of an
//               open flow sequence
//   KEY         a letter or _ then letters, digits, _ or -
//   VALUE       SCALAR | !!opencv-matrix | !!opencv-nd-matrix | [ SCALAR, SCALAR, ... ] (may span
//               lines; not nested)
//   SCALAR      plain: [+-]? [A-Za-z0-9_.] [A-Za-z0-9_.+-]* (numbers, .nan, -.inf, d, 2f, true)
//               | "..." | '...' (no escapes)
//   INDENT      top-level keys at column 1; the keys of a nested map (after a key without a
//               value or with a tag) deeper and aligned; flow continuations deeper than their key
class SubsetChecker {
 public:
  explicit SubsetChecker(std::string_view body) : body_(body) {}

  std::optional<std::string> Check() {
    std::size_t begin = 0;
    while (begin <= body_.size()) {
      std::size_t end = body_.find('\n', begin);
      if (end == std::string_view::npos) end = body_.size();
      row_ = body_.substr(begin, end - begin);
      if (!row_.empty() && row_.back() == '\r') row_.remove_suffix(1);
      ++line_;
      if (auto reason = CheckLine()) return "line " + std::to_string(line_) + ": " + *reason;
      begin = end + 1;
    }
    if (in_flow_) return "line " + std::to_string(flow_line_) + ": '[' is not closed";
    return std::nullopt;
  }

 private:
  std::optional<std::string> CheckLine() {
    if (row_.size() > kMaxLineChars) {
      return "longer than " + std::to_string(kMaxLineChars) + " characters";
    }
    for (char c : row_) {
      const auto byte = static_cast<unsigned char>(c);
      if (byte == '\t') return std::string("tab character (OpenCV YAML allows no tabs)");
      if (byte < 0x20 || byte >= 0x7F) {
        std::ostringstream reason;
        reason << "byte 0x" << std::hex << static_cast<int>(byte)
               << " is not printable ASCII (calibration files are ASCII text)";
        return reason.str();
      }
    }
    if (line_ == 1) {
      // %YAML:1.0 or %YAML 1.x, nothing else on the line.
      const std::size_t digits_end = std::min(row_.find_first_not_of("0123456789", 8), row_.size());
      if (row_.substr(0, 5) != "%YAML" || row_.size() < 9 || (row_[5] != ':' && row_[5] != ' ') ||
          row_.substr(6, 2) != "1." || digits_end == 8 ||
          row_.find_first_not_of(' ', digits_end) != std::string_view::npos) {
        return std::string("not an OpenCV FileStorage YAML file: it must begin with %YAML:1.0");
      }
      return std::nullopt;
    }
    if (line_ == 2 && row_.substr(0, 3) == "---") {
      if (row_.find_first_not_of(' ', 3) != std::string_view::npos) {
        return std::string("nothing may follow the document start '---' (one document per file)");
      }
      return std::nullopt;
    }
    pos_ = row_.find_first_not_of(' ');
    if (pos_ == std::string_view::npos) return std::nullopt;  // blank
    if (pos_ > kMaxIndentChars) {
      return "indented deeper than " + std::to_string(kMaxIndentChars) + " columns";
    }
    if (in_flow_) {
      if (pos_ <= indents_.back()) {
        return Expected("the continuation of '[' indented deeper than its key");
      }
      return FlowItems();
    }
    if (row_[pos_] == '#') return std::nullopt;
    if (auto reason = Indent(pos_)) return reason;
    const char first = row_[pos_];
    if (!std::isalpha(static_cast<unsigned char>(first)) && first != '_') {
      return Expected(
          "a key (a letter or _) followed by ':'; YAML sequences, aliases, flow "
          "maps, document markers and directives are not accepted");
    }
    while (pos_ < row_.size() && (std::isalnum(static_cast<unsigned char>(row_[pos_])) ||
                                  row_[pos_] == '_' || row_[pos_] == '-')) {
      ++pos_;
    }
    if (pos_ >= row_.size() || row_[pos_] != ':') return Expected("':' after the key");
    ++pos_;
    if (pos_ < row_.size() && row_[pos_] != ' ') return Expected("a space after ':'");
    SkipSpaces();
    may_open_ = true;  // a nested map may follow
    if (AtEndOrComment()) return std::nullopt;
    if (row_.substr(pos_, 2) == "!!") {
      const std::size_t tag_end = std::min(row_.find(' ', pos_), row_.size());
      const std::string_view tag = row_.substr(pos_, tag_end - pos_);
      if (tag != "!!opencv-matrix" && tag != "!!opencv-nd-matrix") {
        return "tag '" + std::string(tag) +
               "' is not accepted (only !!opencv-matrix and !!opencv-nd-matrix)";
      }
      pos_ = tag_end;
      return End();
    }
    may_open_ = false;
    if (row_[pos_] == '[') {
      ++pos_;
      in_flow_ = true;
      flow_line_ = line_;
      expect_item_ = true;
      first_item_ = true;
      return FlowItems();
    }
    if (auto reason = Scalar()) return reason;
    return End();
  }

  // Block structure: top-level keys at column 1; a key without a value (or with a tag) may be
  // followed by deeper keys, which open a nested map; otherwise a key must be at the indentation
  // of an open map.
  std::optional<std::string> Indent(std::size_t indent) {
    if (indents_.empty()) {
      if (indent != 0)
        return Expected("the first key at column 1 (top-level keys are not indented)");
      indents_.push_back(0);
    } else if (may_open_ && indent > indents_.back()) {
      indents_.push_back(indent);
    } else {
      while (indents_.size() > 1 && indents_.back() > indent) indents_.pop_back();
      if (indents_.back() != indent) {
        return Expected("a key aligned with the keys of its map (inconsistent indentation)");
      }
    }
    may_open_ = false;
    return std::nullopt;
  }

  // Items of an open [ ... ]: SCALAR (',' SCALAR)* ']' across lines.
  std::optional<std::string> FlowItems() {
    for (;;) {
      SkipSpaces();
      if (pos_ >= row_.size()) return std::nullopt;  // continues on the next line
      const char c = row_[pos_];
      if (c == ']') {
        if (expect_item_ && !first_item_) return Expected("a value after ','");
        ++pos_;
        in_flow_ = false;
        return End();
      }
      if (c == ',') {
        if (expect_item_) return Expected("a value before ','");
        ++pos_;
        expect_item_ = true;
        continue;
      }
      if (!expect_item_) return Expected("',' or ']'");
      if (c == '[' || c == '{')
        return Expected("a number or string (nested [ ] or { } are not accepted)");
      if (auto reason = Scalar()) return reason;
      expect_item_ = false;
      first_item_ = false;
    }
  }

  std::optional<std::string> Scalar() {
    const char c = row_[pos_];
    if (c == '"' || c == '\'') {
      const std::size_t close = row_.find(c, pos_ + 1);
      if (close == std::string_view::npos) return std::string("unterminated quoted string");
      if (row_.substr(pos_ + 1, close - pos_ - 1).find('\\') != std::string_view::npos) {
        return std::string("escapes (\\) in quoted strings are not accepted");
      }
      pos_ = close + 1;
      return std::nullopt;
    }
    // Plain: an optional sign, then a letter, digit, '_' or '.', then those or signs.
    auto word_char = [](char ch) {
      return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '.';
    };
    std::size_t at = pos_;
    if (at < row_.size() && (row_[at] == '-' || row_[at] == '+')) ++at;
    if (at >= row_.size() || !word_char(row_[at])) {
      return Expected("a number, a word or a quoted string");
    }
    while (at < row_.size() && (word_char(row_[at]) || row_[at] == '-' || row_[at] == '+')) ++at;
    pos_ = at;
    return std::nullopt;
  }

  // Only spaces or a comment may follow.
  std::optional<std::string> End() {
    const std::size_t before = pos_;
    SkipSpaces();
    if (pos_ >= row_.size()) return std::nullopt;
    if (row_[pos_] == '#' && pos_ > before) return std::nullopt;
    return Expected("the end of the line or ' #' comment");
  }

  void SkipSpaces() {
    while (pos_ < row_.size() && row_[pos_] == ' ') ++pos_;
  }
  bool AtEndOrComment() const { return pos_ >= row_.size() || row_[pos_] == '#'; }
  std::string Expected(const std::string& what) const {
    return "column " + std::to_string(pos_ + 1) + ": expected " + what;
  }

  std::string_view body_;
  std::string_view row_;
  std::size_t line_ = 0;
  std::size_t pos_ = 0;
  std::vector<std::size_t> indents_;  // indentation of the open maps, outermost first
  bool may_open_ = false;             // the previous key may own a nested map
  bool in_flow_ = false;
  bool expect_item_ = false;
  bool first_item_ = false;
  std::size_t flow_line_ = 0;
};

std::optional<std::string> PreScan(std::string_view text) {
  if (text.empty()) return "file is empty";
  if (text.find('\0') != std::string_view::npos) return "contains a NUL byte: not a text file";
  std::string_view body = text;
  if (body.substr(0, 3) == "\xEF\xBB\xBF") body.remove_prefix(3);  // UTF-8 byte order mark
  if (body.substr(0, 5) != "%YAML") {
    return "not an OpenCV FileStorage YAML file: it must begin with %YAML:1.0";
  }
  return SubsetChecker(body).Check();
}

// Reads the keys of one parsed file, naming the key in every error.
class Reader {
 public:
  Reader(std::string_view text, std::string file) : file_(std::move(file)) {
    if (auto reason = PreScan(text)) Fail("", *reason);
    if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte order mark
    try {
      storage_.open(std::string(text),
                    cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    } catch (const cv::Exception& e) {
      Fail("", CvReason(e));
    } catch (const std::exception& e) {
      Fail("", std::string("cannot parse: ") + OneLine(e.what()));
    }
    if (!storage_.isOpened()) Fail("", "cannot parse as OpenCV FileStorage YAML");
    root_ = storage_.root();
    if (!root_.isMap()) Fail("", "the top level must be a map of keys (image_width: ...)");
    CheckUniqueKeys(root_, "");
  }

  [[noreturn]] void Fail(const std::string& key, const std::string& reason) const {
    throw InputError(file_, key, OneLine(reason));
  }

  // Runs `read` for `key`, turning any OpenCV exception into InputError at that key.
  template <typename Fn>
  auto At(const std::string& key, Fn&& read) const {
    try {
      return read(Required(key));
    } catch (const cv::Exception& e) {
      Fail(key, CvReason(e));
    }
  }

  cv::FileNode Find(const std::string& key) const { return root_[key]; }

  cv::FileNode Required(const std::string& key) const {
    cv::FileNode node = root_[key];
    if (node.empty()) Fail(key, "missing required key");
    return node;
  }

  int Integer(const std::string& key) const {
    return At(key, [&](const cv::FileNode& node) { return IntegerOf(node, key, key); });
  }

  Eigen::MatrixXd Matrix(const std::string& key) const {
    return At(key, [&](const cv::FileNode& node) { return MatrixOf(node, key); });
  }

  Eigen::Matrix3d Matrix3(const std::string& key, const char* what) const {
    const Eigen::MatrixXd m = Matrix(key);
    if (m.rows() != 3 || m.cols() != 3)
      Fail(key, std::string(what) + " must be 3x3, got " + Shape(m));
    return m;
  }

  // K: [fx 0 cx; 0 fy cy; 0 0 1], no skew.
  void Intrinsics(const std::string& key, PinholeCamera* camera) const {
    const Eigen::Matrix3d k = Matrix3(key, "the camera matrix");
    constexpr double kExact = 1e-12;
    if (std::abs(k(1, 0)) > kExact || std::abs(k(2, 0)) > kExact || std::abs(k(2, 1)) > kExact ||
        std::abs(k(2, 2) - 1.0) > kExact) {
      Fail(key, "the camera matrix must have the form [fx 0 cx; 0 fy cy; 0 0 1]; got rows 2-3 [" +
                    Num(k(1, 0)) + " " + Num(k(1, 1)) + " " + Num(k(1, 2)) + "; " + Num(k(2, 0)) +
                    " " + Num(k(2, 1)) + " " + Num(k(2, 2)) + "]");
    }
    if (std::abs(k(0, 1)) > 1e-9 * std::abs(k(0, 0))) {
      Fail(key, "skew K(0,1) = " + Num(k(0, 1)) +
                    " is not supported (cv::projectPoints and cv::stereoCalibrate ignore it)");
    }
    camera->fx_px = k(0, 0);
    camera->fy_px = k(1, 1);
    camera->cx_px = k(0, 2);
    camera->cy_px = k(1, 2);
  }

  std::vector<double> Distortion(const std::string& key) const {
    const Eigen::MatrixXd m = Matrix(key);
    if (m.size() == 0) return {};
    if (m.rows() != 1 && m.cols() != 1) {
      Fail(key, "distortion must be 1xN or Nx1, got " + Shape(m));
    }
    return std::vector<double>(m.data(), m.data() + m.size());
  }

  Eigen::Vector3d Vector3(const std::string& key) const {
    const Eigen::MatrixXd m = Matrix(key);
    if (!((m.rows() == 3 && m.cols() == 1) || (m.rows() == 1 && m.cols() == 3))) {
      Fail(key, "must be 3x1 or 1x3, got " + Shape(m));
    }
    return Eigen::Vector3d(m(0), m(1), m(2));
  }

  bool OptionalFlag(const std::string& key) const {
    if (Find(key).empty()) return false;
    return At(key, [&](const cv::FileNode& node) {
      if (!node.isInt() || (static_cast<int>(node) != 0 && static_cast<int>(node) != 1)) {
        Fail(key, "must be 0 or 1");
      }
      return static_cast<int>(node) == 1;
    });
  }

  const std::string& file() const { return file_; }

 private:
  static std::string Shape(const Eigen::MatrixXd& m) {
    return std::to_string(m.rows()) + "x" + std::to_string(m.cols());
  }

  void CheckUniqueKeys(const cv::FileNode& map, const std::string& key) const {
    std::set<std::string> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const std::string name = (*it).name();
      if (!seen.insert(name).second) {
        Fail(key.empty() ? name : key,
             key.empty() ? "key given twice" : "key '" + name + "' given twice");
      }
    }
  }

  int IntegerOf(const cv::FileNode& node, const std::string& key, const std::string& what) const {
    if (node.isInt()) return static_cast<int>(node);
    if (node.isReal()) {
      const double v = static_cast<double>(node);
      if (std::isfinite(v) && v == std::floor(v) && std::abs(v) <= 2147483647.0) {
        return static_cast<int>(v);
      }
    }
    Fail(key, what + " must be an integer");
  }

  Eigen::MatrixXd MatrixOf(const cv::FileNode& node, const std::string& key) const {
    if (!node.isMap()) {
      Fail(key, "must be an !!opencv-matrix (a map of rows, cols, dt and data)");
    }
    CheckUniqueKeys(node, key);
    for (const char* field : {"rows", "cols", "dt", "data"}) {
      if (node[field].empty()) Fail(key, std::string("matrix has no '") + field + "'");
    }
    constexpr int kMaxSide = 64;  // the largest matrix of the contract is 3x3 or 1x14
    const int rows = IntegerOf(node["rows"], key, "rows");
    const int cols = IntegerOf(node["cols"], key, "cols");
    if (rows < 0 || cols < 0 || rows > kMaxSide || cols > kMaxSide) {
      Fail(key, "matrix of " + std::to_string(rows) + "x" + std::to_string(cols) +
                    " is outside 0..64 rows and columns");
    }
    const cv::FileNode dt = node["dt"];
    const std::string type = dt.isString() ? static_cast<std::string>(dt) : std::string();
    if (type.size() != 1 || std::string("ucwsifd").find(type[0]) == std::string::npos) {
      Fail(key, "dt must be one channel of type u, c, w, s, i, f or d (OpenCV: d for double)");
    }
    const cv::FileNode data = node["data"];
    if (!data.isSeq()) Fail(key, "data must be a sequence of numbers [ ... ]");
    const std::size_t count = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
    if (data.size() != count) {
      Fail(key, "data has " + std::to_string(data.size()) +
                    " numbers but rows x cols = " + std::to_string(rows) + "x" +
                    std::to_string(cols) + " needs " + std::to_string(count));
    }
    Eigen::MatrixXd m(rows, cols);
    std::size_t i = 0;
    for (auto it = data.begin(); it != data.end(); ++it, ++i) {
      const cv::FileNode e = *it;
      if (!e.isInt() && !e.isReal()) Fail(key, "data[" + std::to_string(i) + "] is not a number");
      const double v =
          e.isInt() ? static_cast<double>(static_cast<int>(e)) : static_cast<double>(e);
      const Eigen::Index r = static_cast<Eigen::Index>(i) / cols;
      const Eigen::Index c = static_cast<Eigen::Index>(i) % cols;
      if (!std::isfinite(v)) {
        Fail(key, "entry (" + std::to_string(r) + ", " + std::to_string(c) + ") is not finite");
      }
      m(r, c) = v;
    }
    return m;
  }

  std::string file_;
  cv::FileStorage storage_;
  cv::FileNode root_;
};

PinholeCamera ReadCamera(const Reader& reader, int width, int height, const std::string& k_key,
                         const std::string& d_key) {
  PinholeCamera camera;
  camera.width_px = width;
  camera.height_px = height;
  reader.Intrinsics(k_key, &camera);
  camera.distortion = reader.Distortion(d_key);
  return camera;
}

std::string CameraKey(CameraField field, const std::string& k_key, const std::string& d_key) {
  switch (field) {
    case CameraField::kWidth:
      return "image_width";
    case CameraField::kHeight:
      return "image_height";
    case CameraField::kIntrinsics:
      return k_key;
    case CameraField::kDistortion:
      return d_key;
  }
  return "";
}

std::string StereoKey(StereoField field) {
  switch (field) {
    case StereoField::kWidth:
      return "image_width";
    case StereoField::kHeight:
      return "image_height";
    case StereoField::kLeftIntrinsics:
      return "K1";
    case StereoField::kLeftDistortion:
      return "D1";
    case StereoField::kRightIntrinsics:
      return "K2";
    case StereoField::kRightDistortion:
      return "D2";
    case StereoField::kRotation:
      return "R";
    case StereoField::kTranslation:
      return "T";
  }
  return "";
}

template <typename Fn>
std::string WriteYaml(Fn&& write) {
  try {
    cv::FileStorage storage(
        ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    write(storage);
    return storage.releaseAndGetString();
  } catch (const cv::Exception& e) {
    throw std::runtime_error("cannot format calibration YAML: " + OneLine(e.what()));
  }
}

}  // namespace

PinholeCamera ParseMonoCalibration(std::string_view text, const std::string& file) {
  const Reader reader(text, file);
  const int width = reader.Integer("image_width");
  const int height = reader.Integer("image_height");
  PinholeCamera camera = ReadCamera(reader, width, height, "K", "D");
  if (const std::optional<CameraProblem> problem = FindCameraProblem(camera)) {
    reader.Fail(CameraKey(problem->field, "K", "D"), problem->reason);
  }
  return camera;
}

StereoCalibration ParseStereoCalibration(std::string_view text, const std::string& file) {
  const Reader reader(text, file);
  const int width = reader.Integer("image_width");
  const int height = reader.Integer("image_height");
  StereoCalibration calibration;
  calibration.left = ReadCamera(reader, width, height, "K1", "D1");
  if (const std::optional<CameraProblem> problem = FindCameraProblem(calibration.left)) {
    reader.Fail(CameraKey(problem->field, "K1", "D1"), problem->reason);
  }
  calibration.right = ReadCamera(reader, width, height, "K2", "D2");
  if (const std::optional<CameraProblem> problem = FindCameraProblem(calibration.right)) {
    reader.Fail(CameraKey(problem->field, "K2", "D2"), problem->reason);
  }
  const Eigen::Matrix3d r = reader.Matrix3("R", "R");
  if (const std::optional<std::string> reason = CheckRotation(r)) reader.Fail("R", *reason);
  const Eigen::Vector3d t = reader.Vector3("T");
  calibration.right_from_left = Rigid3(r, t);
  calibration.rectified = reader.OptionalFlag("rectified");
  if (const std::optional<StereoProblem> problem = FindStereoProblem(calibration)) {
    reader.Fail(StereoKey(problem->field), problem->reason);
  }
  return calibration;
}

PinholeCamera ReadMonoCalibration(const std::filesystem::path& path) {
  return ParseMonoCalibration(ReadFileLimited(path, kMaxCalibrationBytes), path.string());
}

StereoCalibration ReadStereoCalibration(const std::filesystem::path& path) {
  return ParseStereoCalibration(ReadFileLimited(path, kMaxCalibrationBytes), path.string());
}

std::string MonoCalibrationToYaml(const PinholeCamera& camera) {
  if (const std::optional<std::string> reason = camera.Check()) {
    throw std::invalid_argument("cannot write an invalid mono calibration: " + *reason);
  }
  return WriteYaml([&](cv::FileStorage& storage) {
    storage << "image_width" << camera.width_px;
    storage << "image_height" << camera.height_px;
    storage << "K" << ToCv(camera.K());
    storage << "D" << DistortionToCv(camera.distortion);
  });
}

std::string StereoCalibrationToYaml(const StereoCalibration& calibration) {
  if (const std::optional<std::string> reason = calibration.Check()) {
    throw std::invalid_argument("cannot write an invalid stereo calibration: " + *reason);
  }
  return WriteYaml([&](cv::FileStorage& storage) {
    storage << "image_width" << calibration.left.width_px;
    storage << "image_height" << calibration.left.height_px;
    storage << "rectified" << (calibration.rectified ? 1 : 0);
    storage << "K1" << ToCv(calibration.left.K());
    storage << "D1" << DistortionToCv(calibration.left.distortion);
    storage << "K2" << ToCv(calibration.right.K());
    storage << "D2" << DistortionToCv(calibration.right.distortion);
    storage << "R" << ToCv(calibration.right_from_left.RotationMatrix());
    storage << "T" << ToCv(calibration.right_from_left.translation);
  });
}

void WriteMonoCalibration(const std::filesystem::path& path, const PinholeCamera& camera) {
  WriteFileAtomic(path, MonoCalibrationToYaml(camera));
}

void WriteStereoCalibration(const std::filesystem::path& path,
                            const StereoCalibration& calibration) {
  WriteFileAtomic(path, StereoCalibrationToYaml(calibration));
}

}  // namespace toolframe::camera
