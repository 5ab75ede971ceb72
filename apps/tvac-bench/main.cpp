// tvac-bench: the command line (docs/cli.md), one file per command in this folder.

#include "apps/tvac-bench/shared.h"
#include "version.h"

int main(int argc, char** argv) {
  using namespace tvac::apps;
  const tvac::cli::Program program{
      "tvac-bench",
      "The thermal-vacuum bench: campaigns on the chamber (or its simulators), the estimator\n"
      "offline and over logs, reports, identification and tuning.",
      tvac::kVersion,
      {offlineCommand(),     simulateCommand(),     replayCommand(),   profileCommand(),
       profileShowCommand(), missionCommand(),      modelCommand(),    modelShowCommand(),
       modelSaveCommand(),   modelOffsetsCommand(), portsCommand(),    runCommand(),
       exportCommand(),      reportCommand(),       identifyCommand(), tuneCommand(),
       calibrateCommand(),   suiteCommand(),        labCommand(),      labInitCommand(),
       labSyncCommand(),     labCheckCommand(),     labRunsCommand()}};
  return tvac::cli::runProgram(program, argc, argv);
}
