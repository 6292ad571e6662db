// The toolframe binary only dispatches; every command lives in lib/toolframe/cli (docs/cli.md).
#include <iostream>

#include "toolframe/cli/app.h"

int main(int argc, char** argv) { return toolframe::cli::Main(argc, argv, std::cout, std::cerr); }
