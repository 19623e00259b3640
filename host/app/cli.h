// The closeup command line: `closeup COMMAND ...`. Returns the exit code;
// every error is one line on stderr.
#pragma once

namespace closeup {

int run_cli(int argc, char** argv);

}  // namespace closeup
