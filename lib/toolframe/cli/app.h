// The toolframe command line: CLI11 subcommands dispatching to handlers (docs/cli.md).
#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace toolframe::cli {

// Exit codes of every command (docs/cli.md).
enum ExitCode : int {
  kExitOk = 0,        // the job ran and succeeded
  kExitFailed = 1,    // the job ran and failed (e.g. a detector found no usable tool frame)
  kExitBadInput = 2,  // bad usage, bad options, or unreadable / invalid input
};

// Parses `args` (args[0] is the program name) and runs the command. Never throws: every error
// becomes a one-line message on `err` and an exit code.
int Run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
int Main(int argc, char** argv, std::ostream& out, std::ostream& err);

}  // namespace toolframe::cli
