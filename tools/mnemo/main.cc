// The mnemo command line: monitors, benchmarks and helpers. Every `mnemo bench` command prints
// one JSON object on stdout and exits non-zero when it could not run.
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "bench_transport.h"
#include "bench_memory.h"
#include "bench_perception.h"
#include "bench_recovery.h"
#include "bench_scale.h"
#include "bench_search.h"
#include "bench_tasks.h"
#include "bench_train.h"
#include "bench_util.h"
#include "bench_world.h"
#include "core/heap.h"
#include "core/shutdown.h"
#include "core/version.h"
#include "draw.h"
#include "eval.h"
#include "export.h"
#include "commands.h"
#include "dds_tools.h"
#include "ros2.h"
#include "run.h"
#include "service/cli_parse.h"

int main(int argc, char** argv) {
  mnemo::InstallShutdownHandler();
  // Its robot drivers and monitors read frames too; refused, frames only cost more page faults.
  if (!mnemo::KeepFrameBuffersInHeap()) std::fprintf(stderr, "mnemo: the C library refused the heap thresholds (core/heap.h)\n");
  CLI::App app{"mnemo: embodied planning stack tools"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "mnemo " + mnemo::VersionString());
  int exit_code = 0;
  // Before the subcommand, and set as the variable so that every participant of this process and
  // of the services it starts (they inherit the environment, each with its own identity) sees it.
  app.add_option_function<std::string>(
         "--security",
         [](const std::string& dir) {
           char real[PATH_MAX];
           if (!realpath(dir.c_str(), real)) throw CLI::ValidationError("--security", "no such keystore: " + dir);
           setenv("MNEMO_SECURITY_KEYSTORE", real, 1);
         },
         "DDS-Security keystore made by tools/make-keystore (sets MNEMO_SECURITY_KEYSTORE): every process "
         "authenticates, is held to its identity's permissions and encrypts mnemo's topics")
      ->check(CLI::ExistingDirectory)
      ->trigger_on_parse();

  mnemo::tools::AddRos2Flag(app);

  auto* bench = app.add_subcommand("bench", "benchmarks (JSON on stdout)");
  bench->require_subcommand(1);
  mnemo::tools::AddTransportBench(*bench, &exit_code);
  mnemo::tools::AddWorldBench(*bench, &exit_code);
  mnemo::tools::AddMemoryBench(*bench, &exit_code);
  mnemo::tools::AddPerceptionBench(*bench, &exit_code);
  mnemo::tools::AddSearchBench(*bench, &exit_code);
  mnemo::tools::AddTasksBench(*bench, &exit_code);
  mnemo::tools::AddTrainBench(*bench, &exit_code);
  mnemo::tools::AddScaleBench(*bench, &exit_code);
  mnemo::tools::AddRecoveryBench(*bench, &exit_code);
  auto results_dir = std::make_shared<std::string>("docs/benchmarks");
  auto* results = bench->add_subcommand("results", "the README's results table, made from the benches' JSON files");
  results->add_option("--dir", *results_dir, "the JSON files `mnemo bench <name> > DIR/<name>.json` wrote")->capture_default_str();
  results->callback([results_dir, &exit_code] {
    std::string table, error;
    if (!mnemo::tools::ResultsTable(*results_dir, &table, &error)) {
      std::fprintf(stderr, "mnemo bench results: %s\n", error.c_str());
      exit_code = 1;
      return;
    }
    std::fputs(table.c_str(), stdout);
  });
  mnemo::tools::AddTopicsCommand(app, &exit_code);
  mnemo::tools::AddEchoCommand(app, &exit_code);
  mnemo::tools::AddHzCommand(app, &exit_code);
  mnemo::tools::AddRecordCommand(app, &exit_code);
  mnemo::tools::AddPlayCommand(app, &exit_code);
  mnemo::tools::AddShmCleanCommand(app, &exit_code);
  mnemo::tools::AddHealthCommand(app, &exit_code);
  mnemo::tools::AddDrawCommands(app, &exit_code);
  mnemo::tools::AddRunCommand(app, &exit_code);
  mnemo::tools::AddExportCommand(app, &exit_code);
  mnemo::tools::AddEvalCommand(app, &exit_code);
  mnemo::tools::AddUpCommand(app, &exit_code);
  mnemo::tools::AddTaskCommand(app, &exit_code);
  mnemo::tools::AddRos2Commands(app, &exit_code);

  int parse_rc = 0;
  if (!mnemo::ParseCommandLine(app, argc, argv, &parse_rc)) return parse_rc;
  return exit_code;
}
