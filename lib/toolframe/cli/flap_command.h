// `toolframe flap` and `toolframe eval flap` (docs/flap.md).
#pragma once

#include <memory>
#include <ostream>

namespace CLI {
class App;
}

namespace toolframe::cli {

// Registers `flap` on `app` and `flap` on `eval`; Run() runs whichever was parsed.
class FlapCommands {
 public:
  FlapCommands(CLI::App& app, CLI::App& eval);
  ~FlapCommands();
  bool parsed() const;
  int Run(std::ostream& out, std::ostream& err);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace toolframe::cli
