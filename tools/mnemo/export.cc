#include "export.h"

#include <sys/stat.h>

#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "datasets.h"

namespace mnemo::tools {

void AddExportCommand(CLI::App& app, int* exit_code) {
  struct Options {
    std::string db = "mnemo-feedback.db";
    std::string out = "mnemo-datasets";
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("export", "the feedback database as JSONL datasets (SFT, preference, stepwise, unpaired, RFT)");
  cmd->add_option("--db", o->db, "the feedback service's SQLite database")->capture_default_str();
  cmd->add_option("--out", o->out, "output folder (created)")->capture_default_str();
  cmd->callback([o, exit_code] {
    struct stat st;
    if (stat(o->db.c_str(), &st) != 0) {
      std::fprintf(stderr, "mnemo export: %s: no such database\n", o->db.c_str());
      *exit_code = 2;
      return;
    }
    if (mkdir(o->out.c_str(), 0755) != 0 && errno != EEXIST) {
      std::fprintf(stderr, "mnemo export: %s: cannot create the output folder\n", o->out.c_str());
      *exit_code = 2;
      return;
    }
    std::string error;
    auto store = store::EpisodeStore::Open(o->db, &error);
    feedback::ExportCounts n;
    if (!store || !feedback::ExportDatasets(*store, o->out, &n, &error)) {
      std::fprintf(stderr, "mnemo export: %s\n", error.c_str());
      *exit_code = 2;
      return;
    }
    nlohmann::json j = {{"job", "export"}, {"db", o->db}, {"out", o->out}, {"episodes", n.episodes},
                        {"skipped_incomplete", n.skipped_incomplete},
                        {"rows", {{"sft", n.sft}, {"preference", n.preference}, {"stepwise", n.stepwise},
                                  {"unpaired", n.unpaired}, {"rft", n.rft}}}};
    std::cout << j.dump(2) << std::endl;
    *exit_code = 0;
  });
}

}  // namespace mnemo::tools
