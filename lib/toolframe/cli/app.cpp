#include "toolframe/cli/app.h"

#include <CLI/CLI.hpp>
#include <exception>
#include <opencv2/core/utils/logger.hpp>

#include "toolframe/cli/commands.h"
#include "toolframe/cli/eval_command.h"
#include "toolframe/cli/flap_command.h"
#include "toolframe/cli/motion_tip_command.h"
#include "toolframe/cli/pivot_command.h"
#include "toolframe/cli/sim_command.h"
#include "toolframe/cli/stereo_tip_command.h"
#include "toolframe/cli/synth_command.h"
#include "toolframe/cli/tactile_command.h"
#include "toolframe/cli/video_command.h"
#include "toolframe/core/version.h"
#include "toolframe/formats/formats.h"

namespace toolframe::cli {
namespace {

// Adds the flags shared by the dataset commands. Option names are also the keys of a --config file.
void AddDatasetArgument(CLI::App* command, std::string* dir) {
  command->add_option("dataset", *dir, "Dataset folder (holding dataset.json)")->required();
}

}  // namespace

int Run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  CLI::App app{
      "toolframe: measure the hand-to-tool-tip transform of a grasped tool from recorded "
      "stereo, video and RGB-D data, and hand it to robot controllers.\n"
      "Exit codes: 0 ok, 1 the job ran and failed, 2 bad usage or unreadable input.",
      "toolframe"};
  app.set_version_flag("--version", std::string(ToolkitVersion()));
  app.set_config("--config", "",
                 "Read options from a TOML/INI file (keys = flag names, sections = "
                 "subcommands, e.g. [dataset.validate] threads = 2)");
  app.require_subcommand(1);
  app.fallthrough();

  // dataset validate / info
  CLI::App* dataset = app.add_subcommand("dataset", "Check and describe recorded datasets");
  dataset->require_subcommand(1);
  DatasetValidateOptions validate;
  bool no_decode = false;
  bool no_progress = false;
  CLI::App* validate_cmd = dataset->add_subcommand(
      "validate",
      "Check a dataset against the format: manifest, paths, matrices, calibration, "
      "every file decoded; exit 2 with one line per problem");
  AddDatasetArgument(validate_cmd, &validate.dataset_dir);
  validate_cmd->add_flag("--no-decode", no_decode,
                         "Only check that files exist (do not decode them)");
  validate_cmd->add_option("--threads", validate.threads, "Worker threads (0 = all cores)")
      ->check(CLI::Range(0, 256));
  validate_cmd->add_flag("--json", validate.json, "Print the report as JSON");
  validate_cmd->add_flag("--no-progress", no_progress, "No progress bar on a terminal");

  DatasetInfoOptions info;
  CLI::App* info_cmd =
      dataset->add_subcommand("info", "Summarise a dataset: sensors, frames, grasps");
  AddDatasetArgument(info_cmd, &info.dataset_dir);
  info_cmd->add_flag("--json", info.json, "Print the summary as JSON");

  FromVideoOptions from_video;
  CLI::App* from_video_cmd = dataset->add_subcommand(
      "from-video", "A video as a mono dataset of demonstration frames (no hand pose)");
  from_video_cmd->add_option("--video", from_video.video, "Video file (any OpenCV reads)")
      ->required();
  from_video_cmd->add_option("--out", from_video.out_dir, "New (or empty) dataset folder")
      ->required();
  from_video_cmd->add_option("--calibration", from_video.calibration,
                             "Mono calibration YAML (default: nominal, f = image width)");
  from_video_cmd->add_option("--every", from_video.every, "Keep every N-th frame");
  from_video_cmd->add_option("--max-frames", from_video.max_frames, "At most this many (0: all)");
  from_video_cmd->add_option("--jpeg-quality", from_video.jpeg_quality, "JPEG quality, 1..100");
  from_video_cmd->add_option("--name", from_video.name, "The dataset's name (default: file stem)");

  // tool validate / show
  CLI::App* tool = app.add_subcommand("tool", "Check and show tool files (tool.json)");
  tool->require_subcommand(1);
  ToolValidateOptions tool_options;
  CLI::App* tool_validate =
      tool->add_subcommand("validate", "Check a tool file against the format");
  CLI::App* tool_show = tool->add_subcommand("show", "Print a tool file, normalised (as --json)");
  for (CLI::App* command : {tool_validate, tool_show}) {
    command->add_option("file", tool_options.tool_file, "Tool file (a tool object or an array)")
        ->required();
  }
  tool_validate->add_flag("--json", tool_options.json, "Print the normalised tool file");

  // export / import
  std::vector<std::string> format_names;
  for (const formats::Format& f : formats::Formats()) format_names.emplace_back(f.name);
  ExportCommandOptions export_options;
  double export_mass_kg = 0.0;
  std::vector<double> export_cog_mm;
  bool list_formats = false;
  CLI::App* export_cmd = app.add_subcommand(
      "export",
      "Write a tool frame as a controller snippet (KUKA, ABB, UR, FANUC, Yaskawa, "
      "Staubli, URDF, ROS 2, JSON, YAML)");
  export_cmd->add_option("--tool", export_options.tool_file, "Tool file to export from");
  export_cmd->add_option("--format", export_options.format, "Output format (--list-formats)")
      ->check(CLI::IsMember(format_names));
  export_cmd->add_flag("--list-formats", list_formats, "List the formats and their precision");
  export_cmd->add_option("--grasp", export_options.grasp,
                         "Which tool of a multi-grasp file (its grasp id)");
  export_cmd->add_option("--name", export_options.name,
                         "Controller-side name (default: the tool's name, made valid)");
  export_cmd->add_option("--index", export_options.index,
                         "Controller tool number: KUKA TOOL_DATA[n] 1-16, FANUC UTOOL[n] 1-10, "
                         "Yaskawa tool 0-63");
  export_cmd->add_option("--position-register", export_options.position_register,
                         "FANUC: the PR used to load UTOOL (overwritten)");
  CLI::Option* mass_option = export_cmd->add_option(
      "--mass-kg", export_mass_kg,
      "Payload mass, kg (default: the tool file's load; ABB needs one: placeholder 1 kg)");
  CLI::Option* cog_option =
      export_cmd
          ->add_option("--cog-mm", export_cog_mm,
                       "Payload centre of gravity X,Y,Z in the parent frame, mm "
                       "(default: midway between flange and tip)")
          ->expected(3)
          ->delimiter(',');
  export_cmd->add_option("--mount", export_options.mount_file,
                         "Tool file with flange_from_hand (parent = the flange, child = the "
                         "tool's parent): exported frame = mount * tool");
  export_cmd->add_option("--parent-frame", export_options.parent_frame,
                         "URDF/ROS 2/JSON/YAML parent frame (default: the tool file's)");
  export_cmd->add_option("--child-frame", export_options.child_frame,
                         "URDF/ROS 2/JSON/YAML child frame (default: the tool file's)");
  export_cmd->add_option("--out", export_options.out_file,
                         "Write here (atomically) instead of stdout");
  export_cmd->add_flag("--force", export_options.force,
                       "Export even when the tool's quality.usable is false");

  ImportCommandOptions import_options;
  int import_index = 0;
  CLI::App* import_cmd = app.add_subcommand(
      "import", "Read a controller snippet back into a tool file (method \"import\")");
  import_cmd->add_option("file", import_options.input_file, "The snippet or controller file")
      ->required();
  import_cmd->add_option("--format", import_options.format, "Input format")
      ->required()
      ->check(CLI::IsMember(format_names));
  CLI::Option* import_index_option = import_cmd->add_option(
      "--index", import_index,
      "Which entry of a file with several: KUKA/FANUC/Yaskawa tool number, Staubli key");
  import_cmd->add_option("--name", import_options.entry_name,
                         "Which entry by name: ABB/Staubli data, URDF joint or child link, ROS "
                         "2 child frame or node");
  import_cmd->add_option("--tool-name", import_options.tool_name,
                         "The tool file's name (default: the snippet's, else \"tool\")");
  import_cmd->add_option("--parent-frame", import_options.parent_frame,
                         "The tool file's parent frame (default: the snippet's, else \"hand\")");
  import_cmd->add_option("--child-frame", import_options.child_frame,
                         "The tool file's child frame (default: the snippet's, else "
                         "\"tool_tip\")");
  import_cmd->add_option("--out", import_options.out_file,
                         "Tool file to write (atomically) instead of stdout");

  // pivot
  PivotCommandOptions pivot_options;
  std::string pivot_robust = "on";
  CLI::App* pivot_cmd = app.add_subcommand(
      "pivot",
      "Pivot (4-point TCP) calibration from flange poses with the tip on one fixed "
      "point; writes OUT/tool.json");
  CLI::Option* poses_option = pivot_cmd->add_option(
      "--poses", pivot_options.poses_file,
      "CSV of base_from_hand poses: 16 numbers (4x4 row-major) or x,y,z,qx,qy,qz,qw per row");
  CLI::Option* pivot_dataset_option = pivot_cmd->add_option(
      "--dataset", pivot_options.dataset_dir, "Dataset whose frames' base_from_hand to use");
  poses_option->excludes(pivot_dataset_option);
  pivot_cmd->add_option("--grasp", pivot_options.grasp, "Dataset: the grasp to calibrate");
  pivot_cmd->add_option("--out", pivot_options.out_dir, "Output folder (gets tool.json)")
      ->required();
  pivot_cmd->add_option("--units", pivot_options.pose_units, "Translation units of --poses")
      ->check(CLI::IsMember({"m", "mm"}));
  pivot_cmd->add_option("--min-spread-deg", pivot_options.min_spread_deg,
                        "Refuse orientations spanning less than this");
  pivot_cmd->add_option("--max-condition", pivot_options.max_condition_number,
                        "Refuse a least-squares system conditioned worse than this");
  double pivot_threshold_mm = 0.0;
  pivot_cmd
      ->add_option("--inlier-threshold-mm", pivot_threshold_mm,
                   "Residual bound for inliers, mm (0: automatic)")
      ->check(CLI::NonNegativeNumber);
  pivot_cmd->add_option("--robust", pivot_robust, "Outlier rejection: on or off (plain LS)")
      ->check(CLI::IsMember({"on", "off"}));
  pivot_cmd
      ->add_option("--holdout", pivot_options.holdout_fraction,
                   "Fraction of poses held out for validation, 0-0.5")
      ->check(CLI::Range(0.0, 0.5));
  pivot_cmd->add_option("--seed", pivot_options.seed, "Seed of RANSAC and the held-out choice");
  pivot_cmd->add_option("--name", pivot_options.name, "The tool file's name");
  pivot_cmd->add_option("--parent-frame", pivot_options.parent_frame, "The poses' flange frame");
  pivot_cmd->add_option("--child-frame", pivot_options.child_frame, "The tool tip frame");
  pivot_cmd->add_flag("--json", pivot_options.json, "Print the result as JSON");

  // stereo-tip
  StereoTipCommandOptions stereo_tip_options;
  stereo_tip::DetectorOptions& so = stereo_tip_options.detector;
  CLI::App* stereo_tip_detect_cmd = app.add_subcommand(
      "stereo-tip", "Paper 1's drill-bit detector: tip, axis and hand_from_tip per grasp");
  stereo_tip_detect_cmd->add_option("--dataset", stereo_tip_options.dataset_dir, "Dataset folder")
      ->required();
  stereo_tip_detect_cmd
      ->add_option("--out", stereo_tip_options.out_dir,
                   "Output folder (detections.jsonl, tool.json)")
      ->required();
  stereo_tip_detect_cmd->add_flag("--overlays", stereo_tip_options.overlays,
                                  "Write overlays/<frame>.png (contour, tip, axis)");
  stereo_tip_detect_cmd->add_flag("--json", stereo_tip_options.json, "Print the summary as JSON");
  stereo_tip_detect_cmd->add_option("--name", stereo_tip_options.name, "The tool's name");
  stereo_tip_detect_cmd->add_option("--threads", so.threads, "Worker threads over frames");
  stereo_tip_detect_cmd->add_option("--aspect-threshold", so.aspect_threshold,
                                    "Below this aspect ratio a frame is \"not found\"");
  stereo_tip_detect_cmd->add_option("--depth-from", so.depth_from, "disparity or both-images")
      ->check(CLI::IsMember({"disparity", "both-images"}));
  stereo_tip_detect_cmd->add_option("--debug-dir", so.debug_dir,
                                    "Write each frame's stage images (PNG) there");
  stereo_tip_detect_cmd->add_option("--bit-length-m", so.bit_length_m,
                                    "Bit length when the dataset gives none (sanity check)");
  stereo_tip_detect_cmd->add_option("--sgbm-block-size", so.disparity.block_size,
                                    "SGBM block size");
  stereo_tip_detect_cmd->add_option("--sgbm-uniqueness", so.disparity.uniqueness_ratio,
                                    "SGBM uniqueness ratio, percent");
  bool with_levelset = false, sgbm_five_way = false, no_extension = false, longest_line = false;
  stereo_tip_detect_cmd->add_flag("--longest-line-axis", longest_line,
                                  "The paper's axis only (no refit through the centre line, 5b)");
  stereo_tip_detect_cmd->add_flag("--no-bit-extension", no_extension,
                                  "Do not follow the bit beyond the depth region (step 3b)");
  stereo_tip_detect_cmd->add_option(
      "--axis-walk-px", so.axis_walk_tolerance_px,
      "Step 5d: walk the refitted axis on along the contour within this many px (0: off)");
  stereo_tip_detect_cmd->add_option("--axis-walk-min-row-deg", so.axis_walk_min_row_angle_deg,
                                    "Step 5d: only for axes at least this far from the rows");
  stereo_tip_detect_cmd->add_option("--min-length-fraction", so.min_length_fraction,
                                    "Check i: the two points at least this many bit lengths apart");
  stereo_tip_detect_cmd->add_option("--max-length-fraction", so.max_length_fraction,
                                    "Check i: the two points at most this many bit lengths apart");
  stereo_tip_detect_cmd->add_option(
      "--min-length-fraction-at-hand", so.min_length_fraction_at_hand,
      "Check i's lower bound where the visible bit ends at the robot's hand (robot.hand_shapes; "
      "<= 0: off)");
  bool keep_hand_pixels = false;
  stereo_tip_detect_cmd->add_flag("--keep-hand-pixels", keep_hand_pixels,
                                  "Keep the matched points on the robot's hand (robot.hand_shapes) "
                                  "in the segmentation (default: dropped)");
  bool region_widths = false;
  stereo_tip_detect_cmd->add_flag(
      "--region-widths", region_widths,
      "Step 5: the second point from the depth region's widths alone (no 5e image trimming)");
  bool raw_right_axis = false;
  stereo_tip_detect_cmd->add_flag("--raw-right-axis", raw_right_axis,
                                  "Check ii against the right image's longest inside line");
  stereo_tip_detect_cmd->add_option("--extension-cone-deg", so.extension.cone_deg,
                                    "Step 3b: directions searched around the region's end, deg");
  stereo_tip_detect_cmd->add_option("--extension-contrast", so.extension.min_contrast_grey,
                                    "Step 3b: the bit's least contrast to both sides, grey levels");
  stereo_tip_detect_cmd->add_option("--extension-cost", so.extension.max_cost_grey,
                                    "Step 3b: largest mean left-right difference on the bit");
  stereo_tip_detect_cmd->add_option("--extension-distinct", so.extension.distinct_ratio,
                                    "Step 3b: match cost at most this of the off-bit cost");
  stereo_tip_detect_cmd->add_option("--contour-close-px", so.contour_close_px,
                                    "Close the contour with a disc of this radius before step 4");
  stereo_tip_detect_cmd->add_flag(
      "--image-second-point", so.second_point_from_image,
      "Step 5c: the image's second point where the region's fails check i");
  stereo_tip_detect_cmd->add_option("--bit-end-edge-fraction", so.bit_end.edge_fraction,
                                    "Step 5c: an edge's least slope, of the profile's strongest");
  stereo_tip_detect_cmd->add_option(
      "--surface-to-axis-radii", so.surface_to_axis_radii,
      "Step 6: 3D points moved this many bit radii away (surface to axis)");
  stereo_tip_detect_cmd->add_flag("--second-point-by-length", so.second_point_by_length,
                                  "The next ratio maximum at a plausible bit length, if needed");
  stereo_tip_detect_cmd->add_option("--extension-gap", so.extension.max_gap_steps,
                                    "Step 3b: failed steps a ray may bridge");
  stereo_tip_detect_cmd->add_flag("--levelset", with_levelset,
                                  "Refine the depth region with the Chan-Vese level set (paper 1)");
  stereo_tip_detect_cmd->add_flag("--sgbm-five-way", sgbm_five_way,
                                  "SGBM with 5 directions (MODE_SGBM) instead of 3 (3WAY)");
  stereo_tip_detect_cmd->add_option("--sgbm-p1", so.disparity.p1_per_channel_px,
                                    "SGBM P1 / block_size^2");
  stereo_tip_detect_cmd->add_option("--sgbm-lr-check-px", so.disparity.disp12_max_diff,
                                    "SGBM left-right check, px (< 0: off)");
  stereo_tip_detect_cmd->add_option("--sgbm-speckle-window", so.disparity.speckle_window,
                                    "SGBM speckle filter window, px (0: off)");
  stereo_tip_detect_cmd->add_option("--sgbm-p2", so.disparity.p2_per_channel_px,
                                    "SGBM P2 / block_size^2");
  stereo_tip_detect_cmd->add_option("--depth-gap-px", so.depth_gap_px,
                                    "Segmentation links pixels this far apart");
  stereo_tip_detect_cmd->add_option("--sgbm-downsample", so.disparity.downsample,
                                    "Disparity at 1/N resolution (1 or 2)");
  stereo_tip_detect_cmd->add_option("--depth-jump-px", so.depth_jump_px,
                                    "Disparity step that separates regions, px");
  stereo_tip_detect_cmd->add_option("--expand-px", so.expand_px,
                                    "Dilation of the region before the level set, px");
  stereo_tip_detect_cmd->add_option("--mu", so.mu, "Level set: length weight");
  stereo_tip_detect_cmd->add_option("--levelset-ring-px", so.levelset_ring_px,
                                    "Level set domain: the ring around the region (0: the window)");
  stereo_tip_detect_cmd->add_option("--levelset-disc-bit-lengths", so.levelset_disc_bit_lengths,
                                    "Level set only within this many bit lengths of the end");
  stereo_tip_detect_cmd->add_option("--levelset-core-px", so.levelset_core_px,
                                    "The region eroded by this stays inside (0: unconstrained)");
  stereo_tip_detect_cmd->add_option("--window-bit-lengths", so.window_bit_lengths,
                                    "Working window: this many bit lengths around the target");
  stereo_tip_detect_cmd->add_option("--hand-reach-m", so.hand_reach_m,
                                    "The tool's region comes within this of the hand, m");
  stereo_tip_detect_cmd->add_option("--depth-margin-m", so.depth_margin_m,
                                    "Disparity search: depths within this of hand and target, m");
  stereo_tip_detect_cmd->add_option("--reprojection-tolerance-px", so.reprojection_tolerance_px,
                                    "Sanity check: tip reprojection in the right image, px");
  stereo_tip_detect_cmd->add_option(
      "--occlusion-margin-m", so.occlusion_margin_m,
      "Sanity check: nothing this much nearer just beyond the tip (0: off)");
  stereo_tip_detect_cmd->add_option(
      "--max-width-diameters", so.max_width_diameters,
      "Sanity check: the bit at most this many times the dataset's tip diameter wide (0: off)");
  stereo_tip_detect_cmd->add_option(
      "--border-margin-px", so.border_margin_px,
      "Sanity check: the tip at least this far inside both images, px (0: off)");
  stereo_tip_detect_cmd->add_option("--axis-tolerance-deg", so.axis_tolerance_deg,
                                    "Sanity check: axis reprojection in the right image, deg");

  // motion-tip
  MotionTipCommandOptions motion_tip_options;
  motion_tip::DetectorOptions& mo = motion_tip_options.detector;
  CLI::App* motion_tip_detect_cmd = app.add_subcommand(
      "motion-tip", "Paper 2's edge-motion tip detector and the ML tip in the hand, per grasp");
  motion_tip_detect_cmd->add_option("--dataset", motion_tip_options.dataset_dir, "Dataset folder")
      ->required();
  motion_tip_detect_cmd
      ->add_option("--out", motion_tip_options.out_dir,
                   "Output folder (detections.jsonl, tool.json)")
      ->required();
  motion_tip_detect_cmd->add_flag("--json", motion_tip_options.json, "Print the summary as JSON");
  motion_tip_detect_cmd->add_option("--name", motion_tip_options.name, "The tool's name");
  motion_tip_detect_cmd->add_option("--threads", mo.threads,
                                    "Worker threads over frames (0: all cores)");
  motion_tip_detect_cmd->add_option("--blur-sigma-px", mo.edges.blur_sigma_px,
                                    "Gaussian smoothing before the edges and block matching");
  motion_tip_detect_cmd->add_option("--canny-low", mo.edges.canny_low, "Canny low threshold");
  motion_tip_detect_cmd->add_option("--canny-high", mo.edges.canny_high, "Canny high threshold");
  motion_tip_detect_cmd->add_flag("--colour-edges,!--grey-edges", mo.edges.colour,
                                  "Edges from the colour channel with the largest gradient (on; "
                                  "--grey-edges: from the grey image)");
  motion_tip_detect_cmd->add_option("--max-edges", mo.edges.max_edges,
                                    "Edge pixels matched per frame, evenly thinned");
  motion_tip_detect_cmd->add_option("--patch-radius-px", mo.motion.patch_radius_px,
                                    "Block matching: the block's radius");
  motion_tip_detect_cmd->add_option("--search-radius-px", mo.motion.search_radius_px,
                                    "Block matching: the largest motion between frames");
  motion_tip_detect_cmd->add_option("--noise-grey", mo.motion.noise_grey,
                                    "Image noise in grey levels (the matching covariance)");
  motion_tip_detect_cmd->add_option("--min-radius-px", mo.interest.min_radius_px,
                                    "Interest operator: the smallest circle radius");
  motion_tip_detect_cmd->add_option("--scales", mo.interest.scales,
                                    "Interest operator: scales, radii growing by sqrt(2)");
  motion_tip_detect_cmd->add_option("--min-response", mo.interest.min_response,
                                    "Interest operator: weakest candidate kept");
  motion_tip_detect_cmd->add_option("--motion", mo.motion.method, "block (paper 2) or lk")
      ->check(CLI::IsMember({"block", "lk"}));
  motion_tip_detect_cmd->add_option("--max-weight", mo.motion.max_weight,
                                    "Cap of an edge's motion weight (Mahalanobis distance)");
  motion_tip_detect_cmd->add_option("--weight-power", mo.interest.weight_power,
                                    "Interest operator: votes carry (weight - 2)^power");
  motion_tip_detect_cmd->add_flag("--speed-votes", mo.interest.speed_votes,
                                  "Interest operator: votes carry the edge's residual speed");
  motion_tip_detect_cmd->add_option(
      "--distal-fraction", mo.distal_fraction,
      "Robot frames: the candidate farthest from the hand among those this share as strong "
      "as the strongest (0: the strongest)");
  motion_tip_detect_cmd->add_option("--distal-max-global-px", mo.distal_max_global_px,
                                    "The distal choice only while the global motion is below this");
  motion_tip_detect_cmd->add_option("--distal-tie-px", mo.distal_tie_px,
                                    "Distances from the hand this near the farthest are a tie");
  motion_tip_detect_cmd->add_flag("--extend-along-axis,!--no-extend-along-axis",
                                  mo.extend_along_axis,
                                  "Robot frames: the chosen point carried along the tool's axis to "
                                  "its last moving edge (on)");
  motion_tip_detect_cmd->add_option("--axis-extend-px", mo.axis_extend_px,
                                    "How far along the axis the point may be carried, px");
  motion_tip_detect_cmd->add_option(
      "--axis-min-anisotropy", mo.axis_min_anisotropy,
      "The nearby edges' normals this many times more across the axis than along it");
  motion_tip_detect_cmd->add_option(
      "--axis-ridge-grey", mo.axis_ridge_grey,
      "Beyond the last edge, on along a moving image ridge of this contrast (0: off)");
  motion_tip_detect_cmd->add_option("--axis-ridge-px", mo.axis_ridge_px,
                                    "How far the ridge may carry the point, px");
  motion_tip_detect_cmd->add_option(
      "--end-min-ratio", mo.end_min_ratio,
      "Robot frames: a corner replaced by the larger-scale end it lies on, this share as strong "
      "(0: off)");
  motion_tip_detect_cmd->add_option("--end-max-offset", mo.end_max_offset,
                                    "The corner within this many of the end's radii of its apex");
  CLI::Option* exclusion_radius_opt = motion_tip_detect_cmd->add_option(
      "--hand-exclusion-m", mo.hand_exclusion_radius_m,
      "The hand capsule's radius, m: robot-frame candidates on its image are dropped (0: off). "
      "Any --hand-exclusion-* flag replaces the dataset's robot.hand_shapes");
  motion_tip_detect_cmd->add_option(
      "--hand-shape-margin-m", mo.hand_shape_margin_m,
      "The dataset's robot.hand_shapes grown by this, m (the hand's outline)");
  motion_tip_detect_cmd->add_option(
      "--end-power", mo.interest.end_power,
      "Interest operator: weight of the voters' spread of normals (0: off)");
  motion_tip_detect_cmd->add_option("--affine-iterations", mo.motion.affine_iterations,
                                    "Global model: reweighting iterations");
  motion_tip_detect_cmd->add_option("--bins-per-radius", mo.interest.bins_per_radius,
                                    "Interest operator: vote bins of max(1, r / this) px");
  std::vector<double> exclusion_from, exclusion_to;
  CLI::Option* exclusion_from_opt =
      motion_tip_detect_cmd
          ->add_option("--hand-exclusion-from", exclusion_from,
                       "The hand capsule's segment start X,Y,Z in the hand frame, m (0,0,-0.2)")
          ->expected(3)
          ->delimiter(',');
  CLI::Option* exclusion_to_opt =
      motion_tip_detect_cmd
          ->add_option("--hand-exclusion-to", exclusion_to,
                       "The hand capsule's segment end X,Y,Z in the hand frame, m (0,0,0.04)")
          ->expected(3)
          ->delimiter(',');
  motion_tip_detect_cmd->add_flag(
      "--static-either-neighbour,!--static-next-only", mo.motion.static_either_neighbour,
      "An edge still against the frame before or the next one is static (on); "
      "--static-next-only: the next one only");
  bool no_static_gate = false;
  motion_tip_detect_cmd->add_flag("--no-static-gate", no_static_gate,
                                  "Search every edge, also those that match at zero motion");
  motion_tip_detect_cmd->add_option("--debug-dir", mo.debug_dir,
                                    "Write each frame's motion-weighted edge map (PNG) there");
  motion_tip_detect_cmd->add_option(
      "--robot-candidates", mo.robot_candidates,
      "Candidates kept per robot frame (the estimate uses the first)");
  motion_tip_detect_cmd->add_option("--demonstration-candidates", mo.demonstration_candidates,
                                    "Candidates kept per demonstration frame");
  double mt_sigma_t = 0, mt_sigma_f = 0, mt_mixing = 0;
  CLI::Option* mt_sigma_t_opt = motion_tip_detect_cmd->add_option(
      "--sigma-t-px", mt_sigma_t, "Detection noise of true detections (default: EM)");
  motion_tip_detect_cmd->add_option(
      "--max-sigma-t-px", motion_tip_options.max_sigma_t_px,
      "EM's ceiling on the detection noise; a grasp reaching it is refused (detections that do "
      "not agree on one tip)");
  CLI::Option* mt_sigma_f_opt = motion_tip_detect_cmd->add_option(
      "--sigma-f-px", mt_sigma_f, "Spread of false detections (default: the half diagonal)");
  CLI::Option* mt_mixing_opt = motion_tip_detect_cmd->add_option(
      "--mixing", mt_mixing, "Share of false detections m (default: EM)");
  motion_tip_detect_cmd->add_option("--prior-radius-m", motion_tip_options.prior_radius_m,
                                    "The tip lies within this of the hand");
  motion_tip_detect_cmd->add_option("--min-rotation-deg",
                                    motion_tip_options.min_rotation_spread_deg,
                                    "Refuse an estimate when the hand turns less than this");
  motion_tip_detect_cmd->add_option("--min-observations", motion_tip_options.min_observations,
                                    "Refuse an estimate from fewer detections");
  motion_tip_detect_cmd->add_option("--detections", motion_tip_options.detections_file,
                                    "Estimate from this detections.jsonl instead of detecting");
  motion_tip_detect_cmd->add_flag("--em-sigma-f", motion_tip_options.em_sigma_f,
                                  "Estimate sigma_f by EM too (default: the half diagonal)");
  motion_tip_detect_cmd->add_flag(
      "--distal-cluster,!--no-distal-cluster", motion_tip_options.distal_cluster,
      "When the detections called false agree on a point farther from the hand, that is the tip "
      "(on)");
  motion_tip_detect_cmd->add_flag("--track", motion_tip_options.track,
                                  "Model each usable grasp's tip and track it: OUT/tracks.jsonl");
  motion_tip_detect_cmd->add_flag("--nelder-mead", motion_tip_options.nelder_mead,
                                  "Solve with the reference Nelder-Mead instead of Ceres");

  // eval
  CLI::App* eval_cmd = app.add_subcommand("eval", "Evaluate detections against truth.json");
  eval_cmd->require_subcommand(1);
  EvalCommandOptions eval_options;
  CLI::App* eval_st_cmd =
      eval_cmd->add_subcommand("stereo-tip", "Outcome classes and error statistics");
  CLI::App* eval_roc_cmd = eval_cmd->add_subcommand("roc", "Sweep the aspect-ratio threshold");
  for (CLI::App* c : {eval_st_cmd, eval_roc_cmd}) {
    c->add_option("--dataset", eval_options.dataset_dir, "Dataset folder (with truth.json)")
        ->required();
    c->add_option("--detections", eval_options.detections_file, "detections.jsonl")->required();
    c->add_option("--position-tolerance-mm", eval_options.position_tolerance_mm,
                  "A tip farther from the truth is a wrong position");
    c->add_option("--axis-tolerance-deg", eval_options.axis_tolerance_deg,
                  "An axis farther from the truth is a wrong orientation");
  }
  EvalMotionTipOptions eval_mt_options;
  CLI::App* eval_mt_cmd = eval_cmd->add_subcommand(
      "motion-tip", "2D hit rate of the strongest candidates and the tip error per grasp");
  eval_mt_cmd
      ->add_option("--dataset", eval_mt_options.dataset_dir, "Dataset folder (with truth.json)")
      ->required();
  eval_mt_cmd->add_option("--detections", eval_mt_options.detections_file, "detections.jsonl")
      ->required();
  eval_mt_cmd->add_option("--tool", eval_mt_options.tool_file, "tool.json, per grasp");
  eval_mt_cmd->add_option("--tracks", eval_mt_options.tracks_file, "tracks.jsonl of --track");
  eval_mt_cmd->add_option("--out", eval_mt_options.out_dir, "Folder for eval.json");
  eval_mt_cmd->add_option("--min-tolerance-px", eval_mt_options.min_tolerance_px,
                          "A hit: within max(this, the tip's image radius)");
  eval_mt_cmd->add_flag("--json", eval_mt_options.json, "Print the report as JSON");
  FlapCommands flap_commands(app, *eval_cmd);
  TactileCommands tactile_commands(app);
  SimCommands sim_commands(app);
  eval_st_cmd->add_option("--tool", eval_options.tool_file, "The fused tool.json, per grasp");
  eval_st_cmd->add_option("--out", eval_options.out_dir, "Folder for eval.json");
  eval_st_cmd->add_flag("--json", eval_options.json, "Print the report as JSON");
  eval_roc_cmd->add_option("--out", eval_options.out_dir, "Folder for roc.csv and roc.json")
      ->required();
  eval_roc_cmd->add_option("--from", eval_options.roc_from, "First threshold");
  eval_roc_cmd->add_option("--to", eval_options.roc_to, "Last threshold");
  eval_roc_cmd->add_option("--step", eval_options.roc_step, "Threshold step");

  // synth
  CLI::App* synth_cmd = app.add_subcommand(
      "synth", "Render synthetic recorded datasets with exact ground truth (truth.json)");
  synth_cmd->require_subcommand(1);
  SynthStereoTipCommand stereo_tip;
  std::string synth_assets;
  CLI::App* stereo_tip_cmd = synth_cmd->add_subcommand(
      "stereo-tip", "Stereo pairs of a hand holding a drill amid clutter (paper 1's setting)");
  synth::StereoTipOptions& st = stereo_tip.options;
  stereo_tip_cmd->add_option("--out", stereo_tip.out_dir, "New (or empty) output folder")
      ->required();
  stereo_tip_cmd->add_option("--count", st.count, "Trials (one grasp each)");
  stereo_tip_cmd->add_option("--seed", st.seed, "Random seed: the same seed gives the same bytes");
  stereo_tip_cmd->add_option("--name", st.name, "The dataset's name (default stereo-tip-seed<S>)");
  stereo_tip_cmd->add_option("--views-per-grasp", st.views_per_grasp,
                             "Views of each grasp from different hand poses");
  stereo_tip_cmd->add_option(
      "--negatives", st.negatives,
      "Share of trials without a visible tip (no bit, occluded, out of view)");
  stereo_tip_cmd->add_option("--grasp-range-deg", st.grasp_range_deg,
                             "Grasp rotation about the handle, uniform in +-this (<= 30)");
  stereo_tip_cmd->add_option("--grasp-jitter-m", st.grasp_jitter_m,
                             "Grasp translation jitter per axis");
  stereo_tip_cmd->add_option("--width", st.width_px, "Image width, px");
  stereo_tip_cmd->add_option("--height", st.height_px, "Image height, px");
  stereo_tip_cmd->add_option("--focal-px", st.focal_px, "Focal length, px");
  stereo_tip_cmd->add_option("--baseline-m", st.baseline_m, "Stereo baseline, m");
  stereo_tip_cmd->add_flag("--raw", st.raw,
                           "An unrectified rig: lens distortion, unequal cameras, a slightly "
                           "turned right camera");
  stereo_tip_cmd->add_option("--tool", st.tool, "drill, screwdriver, pencil or mesh")
      ->check(CLI::IsMember({"drill", "screwdriver", "pencil", "mesh"}));
  stereo_tip_cmd->add_option("--tool-mesh", st.tool_mesh, "With --tool mesh: the mesh file");
  stereo_tip_cmd->add_option("--tool-mesh-scale", st.tool_mesh_scale_to_m,
                             "Mesh units to metres (0.001 for millimetres)");
  std::vector<double> tip_in_mesh, axis_in_mesh;
  CLI::Option* tip_option =
      stereo_tip_cmd->add_option("--tip-in-mesh", tip_in_mesh, "Tip X,Y,Z in the mesh frame, m")
          ->expected(3)
          ->delimiter(',');
  CLI::Option* axis_option =
      stereo_tip_cmd->add_option("--axis-in-mesh", axis_in_mesh, "Tool axis out of the tip X,Y,Z")
          ->expected(3)
          ->delimiter(',');
  stereo_tip_cmd->add_option("--bit-length-m", st.bit_length_m, "Drill bit length, m");
  stereo_tip_cmd->add_option("--bit-diameter-m", st.bit_diameter_m, "Drill bit diameter, m");
  stereo_tip_cmd
      ->add_option("--image-format", st.image_format, "png (lossless) or jpg (--jpeg-quality)")
      ->check(CLI::IsMember({"png", "jpg"}));
  stereo_tip_cmd->add_option("--jpeg-quality", st.jpeg_quality, "JPEG quality, 1..100");
  stereo_tip_cmd->add_option("--clutter-min", st.clutter_min, "Fewest clutter objects per view");
  stereo_tip_cmd->add_option("--clutter-max", st.clutter_max, "Most clutter objects per view");
  stereo_tip_cmd->add_option("--assets", synth_assets,
                             "Folder with utias-workshop-tools/ and opencv-images/ (default: the "
                             "source tree's datasets/third_party)");

  SynthMotionTipCommand motion_tip;
  CLI::App* motion_tip_cmd = synth_cmd->add_subcommand(
      "motion-tip", "Mono video of the hand rotating a grasped tool (paper 2's setting)");
  synth::MotionTipOptions& mt = motion_tip.options;
  motion_tip_cmd->add_option("--out", motion_tip.out_dir, "New (or empty) output folder")
      ->required();
  motion_tip_cmd->add_option("--count", mt.count, "Robot sequences (one grasp each)");
  motion_tip_cmd->add_option("--demonstrations", mt.demonstrations,
                             "Human demonstration sequences after them (no hand pose)");
  motion_tip_cmd->add_option("--seed", mt.seed, "Random seed: the same seed gives the same bytes");
  motion_tip_cmd->add_option("--name", mt.name, "The dataset's name (default motion-tip-seed<S>)");
  motion_tip_cmd->add_option("--frames", mt.frames, "Frames per sequence");
  motion_tip_cmd->add_option("--fps", mt.fps, "Frame rate");
  motion_tip_cmd->add_option("--tool", mt.tool,
                             "drill, pencil, flat-screwdriver (procedural); screwdriver, file, "
                             "allen-key, machinist-hammer, rubber-mallet (meshes); held out from "
                             "development: nut-screwdriver (mesh), flat-brush (procedural)");
  motion_tip_cmd->add_option("--grasp-range-deg", mt.grasp_range_deg, "Grasp rotation, uniform +-");
  motion_tip_cmd->add_option("--width", mt.width_px, "Image width, px");
  motion_tip_cmd->add_option("--height", mt.height_px, "Image height, px");
  motion_tip_cmd->add_option("--focal-px", mt.focal_px, "Focal length, px");
  motion_tip_cmd->add_option("--rotation-amplitude-deg", mt.rotation_amplitude_deg,
                             "The wrist's main swing, +-");
  motion_tip_cmd->add_option("--camera-orbit-deg", mt.camera_orbit_deg,
                             "Move the camera around the hand by up to +- this (0: static)");
  motion_tip_cmd->add_option("--image-format", mt.image_format, "png or jpg")
      ->check(CLI::IsMember({"png", "jpg"}));
  motion_tip_cmd->add_option("--jpeg-quality", mt.jpeg_quality, "JPEG quality, 1..100");
  motion_tip_cmd->add_option("--clutter-min", mt.clutter_min, "Fewest clutter objects");
  motion_tip_cmd->add_option("--clutter-max", mt.clutter_max, "Most clutter objects");
  motion_tip_cmd->add_option("--assets", synth_assets, "As for stereo-tip");

  SynthFlapDepthCommand flap_depth;
  CLI::App* flap_depth_cmd = synth_cmd->add_subcommand(
      "flap-depth",
      "RGB-D sweeps of a finger flipping a hand-held wiper's flap (paper 3's setting)");
  synth::FlapDepthOptions& fd = flap_depth.options;
  flap_depth_cmd->add_option("--out", flap_depth.out_dir, "New (or empty) output folder")
      ->required();
  flap_depth_cmd->add_option("--count", fd.count, "Sweeps (one grasp each)");
  flap_depth_cmd->add_option("--seed", fd.seed, "Random seed: the same seed gives the same bytes");
  flap_depth_cmd->add_option("--name", fd.name, "The dataset's name (default flap-depth-seed<S>)");
  flap_depth_cmd->add_option("--frames", fd.frames, "Frames per sweep");
  flap_depth_cmd->add_option("--fps", fd.fps, "Frame rate");
  flap_depth_cmd->add_option("--angle-start-deg", fd.angle_start_deg, "Flap angle at the start");
  flap_depth_cmd->add_option("--angle-end-deg", fd.angle_end_deg, "Flap angle at the end");
  flap_depth_cmd->add_option("--handle-length-m", fd.handle_length_m, "Handle length");
  flap_depth_cmd->add_option("--handle-width-m", fd.handle_width_m, "Handle width");
  flap_depth_cmd->add_option("--flap-length-m", fd.flap_length_m, "Flap length (from the hinge)");
  flap_depth_cmd->add_option("--flap-width-m", fd.flap_width_m, "Flap width");
  flap_depth_cmd->add_option("--grasp-range-deg", fd.grasp_range_deg, "Grasp rotation, uniform +-");
  bool no_noise = false;
  flap_depth_cmd->add_flag("--no-noise", no_noise, "Exact depth (no RGB-D noise model)");
  flap_depth_cmd->add_flag("--pcd", fd.write_pcd, "Also write organized clouds (binary PCD)");
  flap_depth_cmd->add_option("--image-format", fd.image_format, "Colour images: png or jpg")
      ->check(CLI::IsMember({"png", "jpg"}));
  flap_depth_cmd->add_option("--jpeg-quality", fd.jpeg_quality, "JPEG quality, 1..100");
  flap_depth_cmd->add_option("--assets", synth_assets, "As for stereo-tip");

  SynthDemosCommand demos;
  CLI::App* demos_cmd = synth_cmd->add_subcommand(
      "demos", "The embedded demo datasets (stereo-drill-demo, motion-drill-demo, flap-demo)");
  demos_cmd->add_option("--out", demos.out_dir, "Folder to write ROOT/<name> into")->required();
  demos_cmd->add_option("--only", demos.only, "Only this demo")
      ->check(CLI::IsMember({"stereo-drill-demo", "motion-drill-demo", "flap-demo"}));
  demos_cmd->add_option("--assets", demos.assets_dir, "As for stereo-tip");

  std::vector<std::string> reversed(args.rbegin(), args.rend() - (args.empty() ? 0 : 1));
  try {
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    // Help and version requests (exit code 0) print on `out`; usage errors are one line on `err`.
    if (e.get_exit_code() == 0) {
      app.exit(e, out, err);
      return kExitOk;
    }
    err << "error: " << e.what() << "\n";
    err << "Run 'toolframe --help' (or 'toolframe <command> --help') for usage.\n";
    return kExitBadInput;
  }

  try {
    if (validate_cmd->parsed()) {
      validate.decode = !no_decode;
      validate.progress = !no_progress;
      return RunDatasetValidate(validate, out, err);
    }
    if (info_cmd->parsed()) return RunDatasetInfo(info, out, err);
    if (tool_validate->parsed()) return RunToolValidate(tool_options, out, err);
    if (export_cmd->parsed()) {
      if (list_formats) {
        for (const formats::Format& f : formats::Formats()) {
          out << f.name << std::string(f.name.size() < 13 ? 13 - f.name.size() : 1, ' ')
              << f.description << " [" << f.precision << "]\n";
        }
        return kExitOk;
      }
      if (export_options.tool_file.empty() || export_options.format.empty()) {
        err << "error: export needs --tool FILE and --format F (or --list-formats)\n";
        return kExitBadInput;
      }
      if (mass_option->count() > 0) export_options.mass_kg = export_mass_kg;
      if (cog_option->count() > 0) export_options.cog_mm = export_cog_mm;
      return RunExport(export_options, out, err);
    }
    if (import_cmd->parsed()) {
      if (import_index_option->count() > 0) import_options.index = import_index;
      return RunImport(import_options, out, err);
    }
    if (stereo_tip_detect_cmd->parsed()) {
      so.levelset = with_levelset;
      so.extend_bit = !no_extension;
      so.image_trimmed_width = !region_widths;
      so.drop_hand_pixels = !keep_hand_pixels;
      so.refine_right_axis = !raw_right_axis;
      so.centre_line_axis = !longest_line;
      so.disparity.three_way = !sgbm_five_way;
      return RunStereoTip(stereo_tip_options, out, err);
    }
    if (eval_st_cmd->parsed()) return RunEvalStereoTip(eval_options, out, err);
    if (from_video_cmd->parsed()) return RunFromVideo(from_video, out, err);
    if (motion_tip_detect_cmd->parsed()) {
      mo.motion.static_gate = !no_static_gate;
      if (exclusion_radius_opt->count() > 0 || exclusion_from_opt->count() > 0 ||
          exclusion_to_opt->count() > 0)
        mo.use_dataset_hand_shapes = false;
      if (exclusion_from_opt->count() > 0)
        mo.hand_exclusion_from_m = {exclusion_from[0], exclusion_from[1], exclusion_from[2]};
      if (exclusion_to_opt->count() > 0)
        mo.hand_exclusion_to_m = {exclusion_to[0], exclusion_to[1], exclusion_to[2]};
      if (mt_sigma_t_opt->count() > 0) motion_tip_options.sigma_t_px = mt_sigma_t;
      if (mt_sigma_f_opt->count() > 0) motion_tip_options.sigma_f_px = mt_sigma_f;
      if (mt_mixing_opt->count() > 0) motion_tip_options.mixing = mt_mixing;
      return RunMotionTip(motion_tip_options, out, err);
    }
    if (eval_mt_cmd->parsed()) return RunEvalMotionTip(eval_mt_options, out, err);
    if (flap_commands.parsed()) return flap_commands.Run(out, err);
    if (tactile_commands.parsed()) return tactile_commands.Run(out, err);
    if (sim_commands.parsed()) return sim_commands.Run(out, err);
    if (eval_roc_cmd->parsed()) return RunEvalRoc(eval_options, out, err);
    if (pivot_cmd->parsed()) {
      if (pivot_options.poses_file.empty() == pivot_options.dataset_dir.empty()) {
        err << "error: pivot needs --poses FILE or --dataset DIR\n";
        return kExitBadInput;
      }
      pivot_options.robust = pivot_robust == "on";
      pivot_options.inlier_threshold_m = pivot_threshold_mm / 1000.0;
      return RunPivot(pivot_options, out, err);
    }
    if (demos_cmd->parsed()) return RunSynthDemos(demos, out, err);
    if (flap_depth_cmd->parsed()) {
      flap_depth.options.assets_dir = synth_assets;
      flap_depth.options.noise = !no_noise;
      return RunSynthFlapDepth(flap_depth, out, err);
    }
    if (motion_tip_cmd->parsed()) {
      motion_tip.options.assets_dir = synth_assets;
      return RunSynthMotionTip(motion_tip, out, err);
    }
    if (stereo_tip_cmd->parsed()) {
      stereo_tip.options.assets_dir = synth_assets;
      if (tip_option->count() > 0) {
        stereo_tip.options.tip_in_mesh_m =
            Eigen::Vector3d(tip_in_mesh[0], tip_in_mesh[1], tip_in_mesh[2]);
      }
      if (axis_option->count() > 0) {
        stereo_tip.options.axis_in_mesh =
            Eigen::Vector3d(axis_in_mesh[0], axis_in_mesh[1], axis_in_mesh[2]);
      }
      return RunSynthStereoTip(stereo_tip, out, err);
    }
    if (tool_show->parsed()) {
      tool_options.json = true;
      return RunToolValidate(tool_options, out, err);
    }
  } catch (const std::exception& e) {
    // Handlers report bad input themselves; anything reaching here is a bug or a resource failure.
    err << "error: internal: " << e.what() << "\n";
    return kExitFailed;
  }
  err << "error: no command given\n";
  return kExitBadInput;
}

int Main(int argc, char** argv, std::ostream& out, std::ostream& err) {
  // Decoders' own warnings (e.g. "imdecode_: can't read header") would repeat, in another format,
  // the one-line error toolframe prints for the same file.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  std::vector<std::string> args(argv, argv + argc);
  return Run(args, out, err);
}

}  // namespace toolframe::cli
