// The toolframe binary only dispatches; every command lives in lib/toolframe/cli (docs/cli.md).
#include <iostream>

#include "toolframe/cli/app.h"
#include "toolframe/core/allocator.h"

int main(int argc, char** argv) {
  toolframe::KeepFreedMemory();  // batch processing: reuse the pages of the last frame's buffers
  return toolframe::cli::Main(argc, argv, std::cout, std::cerr);
}
