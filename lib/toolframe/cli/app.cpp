#include "toolframe/cli/app.h"

#include <CLI/CLI.hpp>
#include <exception>
#include <opencv2/core/utils/logger.hpp>

#include "toolframe/cli/commands.h"
#include "toolframe/core/version.h"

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
