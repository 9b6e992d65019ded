// The imunav command's exit codes, one per class of outcome, the same wherever it is caught
// (README "Exit codes"). Library code never exits; the CLI maps its exceptions and the run's
// verdict to these.
#pragma once

namespace imunav::exit_code {

constexpr int kOk = 0;            // done; a run's verdict was ok or degraded (printed on stderr)
constexpr int kInternal = 1;      // an unexpected failure (a bug, or the system refused something)
constexpr int kUsage = 2;         // the command line itself is wrong
constexpr int kInputError = 3;    // bad input: a file, line and field are named
constexpr int kOutputError = 4;   // an output refused (it would replace a user's files) or not written
constexpr int kRunFailed = 5;     // the run ended with verdict "failed": its result is not to be trusted

}  // namespace imunav::exit_code
