// `toolframe sim reach` (docs/sim.md).
#pragma once

#include <memory>
#include <ostream>

namespace CLI {
class App;
}

namespace toolframe::cli {

class SimCommands {
 public:
  explicit SimCommands(CLI::App& app);
  ~SimCommands();
  bool parsed() const;
  int Run(std::ostream& out, std::ostream& err);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace toolframe::cli
