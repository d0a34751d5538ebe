#pragma once
// The command-line tool's handler of SIGBUS: a file it has mapped (core/mapped_file.hpp) that
// another process truncates faults on the next touch of a page past the new end. Instead of dying
// with "Bus error" and no word, the tool says which file changed and exits with status 1, as for
// any bad input. Only the tool installs it: a library (the Python module) leaves the host's signals
// alone.
namespace interfero::tool {

// Installs the handler (sigaction, SA_SIGINFO). A SIGBUS at an address in no live mapping, or one
// sent by another process, takes the default action (a core dump) as if no handler were there.
void install_fault_signals();

}  // namespace interfero::tool
