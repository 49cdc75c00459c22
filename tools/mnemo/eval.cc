// `mnemo eval`: the PARTNR metrics of episodes already run, from the judge's verdicts where they
// are kept: the feedback database (every stored episode, by policy version) or a recording (the
// mnemo/feedback/task messages in an MCAP file, decoded by their embedded IDL). The same figures
// `mnemo run` prints, so a run can be re-scored later, or a recording from a robot scored at all.
#include "eval.h"

#include <sys/stat.h>

#include <iostream>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "bench_util.h"
#include "store/episode_store.h"
#include "idl/cdr_json.h"
#include "idl/schema.h"
#include "record/mcap.h"

namespace mnemo::tools {
namespace {

struct Outcome {
  std::string episode;
  uint32_t policy_version = 0;
  bool success = false;
  double percent_complete = 0, travel_m = 0;
  uint32_t sim_steps = 0, planning_cycles = 0, rearrangements = 0, extraneous = 0;
};

nlohmann::json Metrics(const std::vector<Outcome>& v) {
  std::vector<double> success, complete, travel;
  double steps = 0, cycles = 0;
  uint64_t rearr = 0, extra = 0;
  for (const auto& o : v) {
    success.push_back(o.success ? 1 : 0);
    complete.push_back(o.percent_complete);
    travel.push_back(o.travel_m);
    steps += o.sim_steps;
    cycles += o.planning_cycles;
    rearr += o.rearrangements;
    extra += o.extraneous;
  }
  const double n = static_cast<double>(v.size());
  return {{"episodes", v.size()}, {"success_rate", MeanWithCi(success)}, {"percent_complete", MeanWithCi(complete)},
          {"sim_steps", n ? steps / n : 0.0}, {"planning_cycles", n ? cycles / n : 0.0},
          {"extraneous_actions", rearr ? double(extra) / rearr : 0.0}, {"travel_m", MeanWithCi(travel)}};
}

bool FromDatabase(const std::string& path, std::vector<Outcome>* out, std::string* error) {
  auto store = store::EpisodeStore::Open(path, error);
  if (!store) return false;
  return store->ForEachEpisode(
      [&](const records::EpisodeRecord& r) {
        if (!r.has_outcome()) return true;  // stored incomplete, without a verdict: nothing to score
        const auto& m = r.outcome();
        out->push_back({r.episode_id(), r.policy_version(), m.success(), m.percent_complete(), m.travel_m(),
                        m.sim_steps(), m.planning_cycles(), m.rearrangements(), m.extraneous_actions()});
        return true;
      },
      error);
}

bool FromRecording(const std::string& path, std::vector<Outcome>* out, std::string* error) {
  std::map<uint16_t, mcap::Schema> schemas;
  std::map<uint16_t, std::pair<std::string, uint16_t>> channels;  // id -> topic, schema
  std::map<uint16_t, idl::Schema> parsed;                          // by schema id
  std::set<std::string> seen;
  std::string decode_error;
  mcap::ReadCallbacks cb;
  cb.on_schema = [&](const mcap::Schema& s) { schemas[s.id] = s; };
  cb.on_channel = [&](const mcap::Channel& c) { channels[c.id] = {c.topic, c.schema_id}; };
  cb.on_message = [&](const mcap::Message& m) {
    const auto& [topic, schema_id] = channels[m.channel_id];
    if (topic != "mnemo/feedback/task") return true;
    // Decoded by the IDL the recording carries, not by this build's: old recordings still score.
    if (!parsed.count(schema_id)) {
      idl::Schema s;
      if (!idl::Schema::Parse(schemas[schema_id].data, &s, &decode_error)) {
        decode_error = "schema " + schemas[schema_id].name + ": " + decode_error;
        return false;
      }
      parsed[schema_id] = std::move(s);
    }
    nlohmann::json j;
    idl::DecodeOptions o;
    o.enum_names = false;
    if (!idl::DecodeCdr(parsed[schema_id], schemas[schema_id].name, m.data, m.size, o, &j, &decode_error)) {
      decode_error = "a message on " + topic + ": " + decode_error;
      return false;
    }
    const std::string episode = j.value("episode_id", std::string());
    if (!seen.insert(episode).second) return true;  // one verdict per episode
    out->push_back({episode, 0, j.value("success", false), j.value("percent_complete", 0.0), j.value("travel_m", 0.0),
                    j.value("sim_steps", 0u), j.value("planning_cycles", 0u), j.value("rearrangements", 0u),
                    j.value("extraneous_actions", 0u)});
    return true;
  };
  mcap::ReadSummary summary;
  if (!mcap::ReadFile(path, cb, /*allow_truncated=*/true, &summary, error)) return false;
  if (!decode_error.empty()) {
    *error = path + ": " + decode_error;
    return false;
  }
  return true;
}

}  // namespace

void AddEvalCommand(CLI::App& app, int* exit_code) {
  struct Options {
    std::string db, recording;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("eval", "PARTNR metrics of episodes already run: from the feedback database or a recording");
  auto* db = cmd->add_option("--db", o->db, "the feedback service's SQLite database")->check(CLI::ExistingFile);
  auto* rec = cmd->add_option("--recording", o->recording, "an MCAP recording holding mnemo/feedback/task")
                  ->check(CLI::ExistingFile);
  db->excludes(rec);
  cmd->callback([o, exit_code, cmd] {
    if (o->db.empty() && o->recording.empty()) {
      std::cerr << "mnemo eval: give --db FILE or --recording FILE.mcap\n" << cmd->help();
      *exit_code = 2;
      return;
    }
    std::vector<Outcome> outcomes;
    std::string error;
    const bool ok = o->db.empty() ? FromRecording(o->recording, &outcomes, &error) : FromDatabase(o->db, &outcomes, &error);
    if (!ok) {
      std::cerr << "mnemo eval: " << error << "\n";
      *exit_code = 1;
      return;
    }
    nlohmann::json out = {{"job", "eval"},
                          {"source", o->db.empty() ? nlohmann::json{{"recording", o->recording}}
                                                   : nlohmann::json{{"db", o->db}}},
                          {"partnr", Metrics(outcomes)}};
    if (!o->db.empty()) {
      std::map<uint32_t, std::vector<Outcome>> by_version;
      for (const auto& x : outcomes) by_version[x.policy_version].push_back(x);
      nlohmann::json v = nlohmann::json::object();
      for (const auto& [version, xs] : by_version) v[std::to_string(version)] = Metrics(xs);
      out["by_policy_version"] = v;
    }
    std::cout << out.dump(2) << std::endl;
    *exit_code = outcomes.empty() ? 1 : 0;
  });
}

}  // namespace mnemo::tools
