// The mnemo command line: monitors, benchmarks and helpers. Every `mnemo bench` command prints
// one JSON object on stdout and exits non-zero when it could not run.
#include <cstdio>

#include <CLI/CLI.hpp>

#include "bench_transport.h"
#include "bench_memory.h"
#include "bench_search.h"
#include "bench_tasks.h"
#include "bench_train.h"
#include "bench_world.h"
#include "core/shutdown.h"
#include "draw.h"
#include "eval.h"
#include "export.h"
#include "introspect.h"
#include "monitor.h"
#include "run.h"
#include "task.h"
#include "service/cli_parse.h"

int main(int argc, char** argv) {
  mnemo::InstallShutdownHandler();
  CLI::App app{"mnemo: embodied planning stack tools"};
  app.require_subcommand(1);
  int exit_code = 0;

  auto* bench = app.add_subcommand("bench", "benchmarks (JSON on stdout)");
  bench->require_subcommand(1);
  mnemo::tools::AddTransportBench(*bench, &exit_code);
  mnemo::tools::AddWorldBench(*bench, &exit_code);
  mnemo::tools::AddMemoryBench(*bench, &exit_code);
  mnemo::tools::AddSearchBench(*bench, &exit_code);
  mnemo::tools::AddTasksBench(*bench, &exit_code);
  mnemo::tools::AddTrainBench(*bench, &exit_code);
  mnemo::tools::AddIntrospectionCommands(app, &exit_code);
  mnemo::tools::AddRecordCommands(app, &exit_code);
  mnemo::tools::AddMonitorCommands(app, &exit_code);
  mnemo::tools::AddDrawCommands(app, &exit_code);
  mnemo::tools::AddRunCommand(app, &exit_code);
  mnemo::tools::AddExportCommand(app, &exit_code);
  mnemo::tools::AddEvalCommand(app, &exit_code);
  mnemo::tools::AddTaskCommands(app, &exit_code);

  int parse_rc = 0;
  if (!mnemo::ParseCommandLine(app, argc, argv, &parse_rc)) return parse_rc;
  return exit_code;
}
