// Internal to the synth module: the parts every scene is built from (procedural drill and hand,
// assets, file writers). Not installed API.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "toolframe/camera/pinhole.h"
#include "toolframe/core/rigid3.h"
#include "toolframe/render/mesh.h"
#include "toolframe/render/renderer.h"
#include "toolframe/synth/random.h"

namespace toolframe::synth::internal {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDeg = kPi / 180.0;

Rigid3 Translation(const Eigen::Vector3d& t);
Eigen::Matrix3d Aa(double angle, const Eigen::Vector3d& axis);

// The drill in its own frame D: the bit along +z, its tip at TipInDrill(); the handle hangs down
// along -y from the body. Metres.
Eigen::Vector3d TipInDrill(double bit_length_m);
render::TriangleMesh DrillBody();
render::TriangleMesh DrillBit(double length_m, double diameter_m);
// A gripper hand in its frame H: palm in the z = 0 plane (z out of the palm), wrist along -z,
// fingers closing around a handle that runs along x at z = 0.045.
render::TriangleMesh Hand();
// Hand()'s parts as axis-aligned boxes in H (min, max corners; the wrist's cylinder by its bounding
// box): what a synthetic dataset writes as robot.hand_shapes.
std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> HandBoxes();
// HandBoxes() as the manifest's robot.hand_shapes array (boxes with min_m and max_m).
nlohmann::ordered_json HandShapesJson();
// A human demonstrator's hand and forearm (skin and sleeve colours), the same grip as Hand().
render::TriangleMesh HumanHand();
// hand_from_drill for a grasp: the handle centre at (0, 0, 0.045) in the hand (plus jitter), the
// handle along x_H, the bit along z_H (out of the palm), turned by `angle` about the handle axis.
Rigid3 HandFromDrill(double angle_rad, const Eigen::Vector3d& jitter_m);

// A tool to hold: its body and tip-part meshes in the tool frame, and where it is held.
struct HeldTool {
  render::TriangleMesh body;
  render::TriangleMesh tip_part;
  Rigid3 hand_from_tool_nominal;  // before the grasp rotation
  Eigen::Vector3d grasp_axis_in_hand = Eigen::Vector3d::UnitX();
  Eigen::Vector3d grasp_point_in_hand = Eigen::Vector3d(0, 0, 0.045);
  Rigid3 tool_from_tip;       // origin at the tip, z along the tool out of the tip
  double tip_length_m = 0.0;  // the tip part's length and diameter for the truth; 0: unknown
  double tip_diameter_m = 0.0;
  // A flat or rounded far end's half-extent around the tip (MeshTool; 0 for a point): its centre
  // counts as seen when the end is seen within this depth of it (TipSeen).
  double end_radius_m = 0.0;
  // The tool's other working ends, in the tool frame (MeshTool with tip_at_thick_end: a hammer's
  // peen, a mallet's second face), each with its end's half-extent; their triangles are in
  // tip_part too. Empty for a tool with one tip.
  struct OtherTip {
    Eigen::Vector3d in_tool = Eigen::Vector3d::Zero();
    double end_radius_m = 0.0;
  };
  std::vector<OtherTip> other_tips;
  // false: the tip part is drawn in the tool's own material (a hammer's head, a brush's
  // bristles), not as metal.
  bool tip_is_metal = true;
};
// hand_from_tool for a grasp turned by `angle` about the grasp axis and shifted by `jitter`.
Rigid3 HandFromTool(const HeldTool& tool, double angle_rad, const Eigen::Vector3d& jitter_m);
// The procedural drill (pistol grip, the bit its tip part).
HeldTool DrillTool(double bit_length_m, double bit_diameter_m);
// A mesh held along its longest side with the tip found automatically: the centre of the end
// towards the thinner side, the surface point nearest the centroid of the vertices within 1 mm of
// its farthest extent. With `tip_at_thick_end` (a hammer) the head is at the thicker end and its
// two ends across the handle are the working tips, found the same way along the head: the
// blunter (larger) end is the tip (a hammer's face), the other one `other_tips` (its peen, or a
// mallet's second face). The tip frame's z stays along the handle, out of the head.
HeldTool MeshTool(const render::TriangleMesh& mesh, bool tip_at_thick_end);
// A mesh with its tip and tool axis (pointing out of the tip) given in the mesh frame: held on the
// axis 65 % of the mesh's extent behind the tip. Throws std::invalid_argument when the tip lies
// more than 5 mm outside the mesh's bounds or the axis is zero.
HeldTool MeshToolWithTip(const render::TriangleMesh& mesh, const Eigen::Vector3d& tip_in_mesh,
                         const Eigen::Vector3d& axis_in_mesh);
// Procedural screwdriver (handle, shaft of `shaft_length_m`, flat blade) and pencil (hexagonal,
// sharpened), tip along +x.
HeldTool ScrewdriverTool(double shaft_length_m, double shaft_diameter_m);
HeldTool PencilTool(double length_m, double diameter_m);
// Procedural flat paint brush, tip along +x: a round wooden handle, a metal ferrule and a block of
// bristles `bristle_width_m` wide and 45 mm long, thinning from 9.5 to 3 mm towards a slightly
// ragged straight end (strips of bristles of jittered length and shade). The tip is the end's
// centre; `end_radius_m` half the width.
HeldTool FlatBrushTool(double bristle_width_m);
// A UTIAS workshop-tool mesh (millimetres) by name, scaled to metres, from `dir_or_empty`'s
// utias-workshop-tools/<name>/mesh.ply (DefaultAssetsDir() when empty).
render::TriangleMesh LoadWorkshopMesh(const std::filesystem::path& dir_or_empty,
                                      const std::string& name);

struct Assets {
  std::vector<render::TriangleMesh> clutter_meshes;  // the UTIAS workshop tools, metres
  std::vector<std::string> clutter_names;
  std::vector<cv::Mat> photos;  // RGB
};
// From `dir`, or DefaultAssetsDir() when it is empty. Throws InputError naming the missing file.
// `with_photos` false: the clutter meshes only (a scene without a photo backdrop).
Assets LoadAssets(const std::filesystem::path& dir, bool with_photos = true);

// A random crop of `rgb` resized to width x height.
render::ImageRgb8 Crop(const cv::Mat& rgb, Random& random, int width, int height);

nlohmann::ordered_json Matrix(const Rigid3& t);
nlohmann::ordered_json Vector(const Eigen::Vector3d& v);
// PNG or JPEG (by extension, quality 95), through WriteFileAtomic.
// PNG, or JPEG of the given quality when the path ends in .jpg.
void WriteImage(const std::filesystem::path& path, const std::vector<std::uint8_t>& rgb, int width,
                int height, int jpeg_quality = 95);
void WriteLabels(const std::filesystem::path& path, const std::vector<std::uint16_t>& labels,
                 int width, int height);
// Whether the tip is seen in a view: some pixel within 2 px of its projection carries
// `tip_label` with a depth within `depth_tolerance_m` (5 mm; a wide end's radius) of the tip's
// (not hidden behind something else).
bool TipSeen(const render::RenderedView& view, const Eigen::Vector2d& px, double tip_z,
             std::uint16_t tip_label, double depth_tolerance_m = 0.005);

// "g0007": `prefix` and `number` zero-padded to `digits`.
std::string Id(const std::string& prefix, int number, int digits);

// Why the image options are unusable ("--flag: reason"), or "".
std::string CheckCamera(int width_px, int height_px, double focal_px);
// Likewise for --image-format and --clutter-min/--clutter-max.
std::string CheckImageFormatAndClutter(const std::string& image_format, int jpeg_quality,
                                       int clutter_min, int clutter_max);
// A pinhole with square pixels and the principal point at the image centre.
render::Intrinsics CentredIntrinsics(int width_px, int height_px, double focal_px);
camera::PinholeCamera ToPinhole(const render::Intrinsics& k);

// A random matte colour (no vertex colours) with a random specular weight up to `max_specular`.
render::Material RandomMaterial(Random& random, double lo, double hi, double max_specular);

// The background photos as textured walls: real depth behind the scene (so the photo has
// disparity and parallax, and moves when the camera moves), lit like the rest of the scene.
struct Backdrops {
  std::vector<int> meshes;  // one quad per photo, kBackdropWidthM wide, the photo's aspect
  std::vector<double> height_m;
};
inline constexpr double kBackdropWidthM = 3.0;
Backdrops AddBackdrops(render::Renderer* renderer, const std::vector<cv::Mat>& photos);
// A random wall (label 0, background) facing the camera within 15 degrees, at least
// `min_depth_m` away and far enough that the view covers 55-90 % of its width; shifted at random
// within what keeps the view covered.
render::DrawItem BackdropItem(const Backdrops& backdrops, Random& random,
                              const render::Intrinsics& k, double min_depth_m);
// Ambient in [ambient_lo, ambient_hi] and 1..max_lights directional lights from the camera's side.
render::Lighting RandomLighting(Random& random, double ambient_lo, double ambient_hi,
                                int max_lights);

// The manifest's common keys (format, name, description, robot frames) and the final write of
// dataset.json and truth.json into `temp`.
nlohmann::ordered_json ManifestHeader(const std::string& name, const std::string& description);
void WriteManifestAndTruth(const std::filesystem::path& temp,
                           const nlohmann::ordered_json& manifest,
                           const nlohmann::ordered_json& truth);

// A new sibling folder `out_dir`.partial-<pid> to build a dataset in, after checking that `out_dir`
// is new or empty; and the final rename. Both throw InputError.
std::filesystem::path BeginDataset(const std::filesystem::path& out_dir,
                                   const std::vector<std::string>& subdirs);
void FinishDataset(const std::filesystem::path& temp, const std::filesystem::path& out_dir);

}  // namespace toolframe::synth::internal
