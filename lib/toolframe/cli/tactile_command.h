// `toolframe tactile learn` and `toolframe tactile features` (docs/tactile.md).
#pragma once

#include <memory>
#include <ostream>

namespace CLI {
class App;
}

namespace toolframe::cli {

// Registers `tactile` (with `learn` and `features`) on `app`; Run() runs whichever was parsed.
class TactileCommands {
 public:
  explicit TactileCommands(CLI::App& app);
  ~TactileCommands();
  bool parsed() const;
  int Run(std::ostream& out, std::ostream& err);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace toolframe::cli
