#include "export.h"

#include <sys/stat.h>

#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "datasets.h"
#include "export_epm.h"

namespace mnemo::tools {

void AddExportCommand(CLI::App& app, int* exit_code) {
  struct Options {
    std::string db = "mnemo-feedback.db";
    std::string out = "mnemo-datasets";
    std::string recording;
    double temperature = 0.3;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("export", "the feedback database as JSONL datasets (SFT, preference, stepwise, unpaired, RFT; with --recording, EPM updates)");
  cmd->add_option("--db", o->db, "the feedback service's SQLite database")->capture_default_str();
  cmd->add_option("--out", o->out, "output folder (created)")->capture_default_str();
  cmd->add_option("--recording", o->recording,
                  "an MCAP recording of mnemo/camera/frames_compressed, mnemo/memory/updates and mnemo/memory/state: "
                  "also writes epm.jsonl (the memory's ops per frame, corrected by the database's feedback) and epm_frames/")
      ->check(CLI::ExistingFile);
  cmd->add_option("--temperature", o->temperature, "DDAFT's tau for epm.jsonl's episode weights")->capture_default_str();
  cmd->callback([o, exit_code] {
    struct stat st;
    const bool have_db = stat(o->db.c_str(), &st) == 0;
    if (!have_db && o->recording.empty()) {
      std::fprintf(stderr, "mnemo export: %s: no such database\n", o->db.c_str());
      *exit_code = 2;
      return;
    }
    if (!have_db) std::fprintf(stderr, "mnemo export: %s: no such database; epm.jsonl uncorrected, every weight 1\n", o->db.c_str());
    if (mkdir(o->out.c_str(), 0755) != 0 && errno != EEXIST) {
      std::fprintf(stderr, "mnemo export: %s: cannot create the output folder\n", o->out.c_str());
      *exit_code = 2;
      return;
    }
    std::string error;
    std::unique_ptr<store::EpisodeStore> store;
    feedback::ExportCounts n;
    if (have_db) {
      store = store::EpisodeStore::Open(o->db, &error);
      if (!store || !feedback::ExportDatasets(*store, o->out, &n, &error)) {
        std::fprintf(stderr, "mnemo export: %s\n", error.c_str());
        *exit_code = 2;
        return;
      }
    }
    nlohmann::json j = {{"job", "export"}, {"db", have_db ? nlohmann::json(o->db) : nlohmann::json(nullptr)}, {"out", o->out},
                        {"episodes", n.episodes}, {"skipped_incomplete", n.skipped_incomplete},
                        {"rows", {{"sft", n.sft}, {"preference", n.preference}, {"stepwise", n.stepwise},
                                  {"unpaired", n.unpaired}, {"rft", n.rft}}}};
    if (!o->recording.empty()) {
      EpmExportCounts e;
      if (!ExportEpm({o->recording, o->out, o->temperature}, store.get(), &e, &error)) {
        std::fprintf(stderr, "mnemo export: %s\n", error.c_str());
        *exit_code = 2;
        return;
      }
      j["rows"]["epm"] = e.rows;
      j["epm"] = {{"recording", o->recording}, {"memory_updates", e.updates}, {"rows", e.rows},
                  {"skipped", {{"no_frame", e.no_frame}, {"no_memory_before", e.no_memory_before}}},
                  {"ops_relabelled", e.relabelled}, {"ops_dropped", e.dropped}, {"ops_inexpressible", e.inexpressible}, {"episodes", e.episodes},
                  {"episodes_with_feedback", e.episodes_with_feedback}, {"episodes_without_record", e.episodes_without_record}};
    }
    std::cout << j.dump(2) << std::endl;
    *exit_code = 0;
  });
}

}  // namespace mnemo::tools
