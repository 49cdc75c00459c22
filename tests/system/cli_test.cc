// The mnemo CLI as a user runs it.
#include <dirent.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include <sqlite3.h>

#include <regex>
#include <tuple>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <opencv2/imgcodecs.hpp>

#include "core/inbox.h"
#include "dds/endpoint.h"
#include "dds/health_publisher.h"
#include "dds/topics.h"
#include "dds_test_support.h"
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/healthPubSubTypes.h"
#include "mnemo/records/episode.pb.h"
#include "ops.h"
#include "test_support.h"

namespace mnemo {
namespace {

using namespace std::chrono_literals;

std::unique_ptr<Subprocess> RunMnemo(std::vector<std::string> argv) {
  argv.insert(argv.begin(), "mnemo");
  return test::Start(std::move(argv));
}

std::string Joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += l + "\n";
  return out;
}

TEST(Cli, TopicsJsonIsTheContract) {
  auto p = RunMnemo({"topics", "--contract", "--json"});
  ASSERT_EQ(p->Wait(30s).value_or(-1), 0);
  const auto j = nlohmann::json::parse(Joined(p->Lines()));
  // mnemo's topics, then ROS 2 mode's in ROS 2's standard types.
  std::vector<dds::TopicSpec> all(dds::topics::kAll.begin(), dds::topics::kAll.end());
  all.insert(all.end(), dds::topics::kRos2.begin(), dds::topics::kRos2.end());
  ASSERT_EQ(j.size(), all.size());
  for (size_t i = 0; i < j.size(); ++i) {
    EXPECT_EQ(j[i]["name"], std::string(all[i].name));
    EXPECT_EQ(j[i]["type"], std::string(all[i].type));
  }
}

TEST(Cli, UnknownCommandExitsNonZero) {
  auto p = RunMnemo({"no-such-command"});
  EXPECT_NE(p->Wait(30s).value_or(0), 0);
}

bool Alive(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("State:", 0) == 0) return line.find('Z') == std::string::npos;
  }
  return false;
}

// A test killed midway (SIGKILL, no cleanup) must leave no process behind: the benchmark's
// publisher child is tied to its parent by PR_SET_PDEATHSIG.
TEST(Cli, KillingTheParentStopsItsChildren) {
  auto p = RunMnemo({"bench", "transport", "--seconds", "30", "--variants", "project"});
  std::vector<pid_t> children;
  for (int i = 0; i < 400 && children.empty(); ++i) {  // bounded: 20 s
    children = ChildrenOf(p->pid());
    if (children.empty()) std::this_thread::sleep_for(50ms);  // polling /proc: no event to wait on
  }
  ASSERT_FALSE(children.empty()) << "the benchmark started no publisher process";
  p->Signal(SIGKILL);
  p->Wait(10s);
  for (pid_t c : children) {
    bool gone = false;
    for (int i = 0; i < 200 && !gone; ++i) {
      gone = !Alive(c);
      if (!gone) std::this_thread::sleep_for(50ms);
    }
    EXPECT_TRUE(gone) << "child " << c << " outlived its killed parent";
  }
}

}  // namespace
}  // namespace mnemo

namespace mnemo {
namespace {

// The JSON object a mnemo command printed after its progress lines ("{" to "}" at line starts);
// the other lines go to `log`.
nlohmann::json JsonOf(const std::vector<std::string>& lines, std::string* log = nullptr) {
  std::string json;
  bool in = false;
  for (const auto& l : lines) {
    if (l == "{") in = true;
    if (in) json += l + "\n";
    else if (log) *log += l + "\n";
    if (l == "}") in = false;
  }
  return json.empty() ? nlohmann::json() : nlohmann::json::parse(json);
}

// Output of `mnemo run`: the JSON object after the progress lines.
// `log` gets what the run printed besides its JSON (progress, the services' warnings).
nlohmann::json RunJson(const std::vector<std::string>& args, std::string* log = nullptr) {
  Subprocess::Options o;
  o.argv = {test::BinaryPath("mnemo"), "run", "--domain", std::to_string(test::TestDomain())};
  o.argv.insert(o.argv.end(), args.begin(), args.end());
  // Each run its own feedback database unless the test names one (never the working directory's).
  if (std::find(args.begin(), args.end(), "--db") == args.end()) {
    o.argv.insert(o.argv.end(), {"--db", test::TempDir("run_db") + "/feedback.db"});
  }
  // No report unless the test asks for one (never into the working directory, which runs share).
  if (std::find(args.begin(), args.end(), "--report") == args.end()) o.argv.insert(o.argv.end(), {"--report", ""});
  std::string error;
  auto p = Subprocess::Start(o, &error);
  EXPECT_TRUE(p) << error;
  if (!p) return nlohmann::json();
  EXPECT_EQ(p->Wait(std::chrono::seconds(150)).value_or(-1), 0) << Joined(p->Lines());
  return JsonOf(p->Lines(), log);
}

// The README's main job end to end: camera_source, memory and planner as real processes complete
// a rearrangement task ("Move the mug to the counter top." in home 0).
TEST(Cli, RunCompletesARearrangementWithTheRealServices) {
  const auto j = RunJson({"--seeds", "0-0", "--gt-detector"});
  ASSERT_TRUE(j.is_object());
  ASSERT_EQ(j["episodes"].size(), 1u);
  const auto& e = j["episodes"][0];
  EXPECT_TRUE(e["success"].get<bool>()) << e.dump();
  EXPECT_DOUBLE_EQ(e["percent_complete"].get<double>(), 1.0);
  EXPECT_GT(e["sim_steps"].get<int>(), 2);
  EXPECT_DOUBLE_EQ(j["partnr"]["success_rate"]["mean"].get<double>(), 1.0);
  EXPECT_NE(e["planner_status"].get<std::string>().find("believes"), std::string::npos) << e.dump();
}

// Lossless, deterministic rollouts: with the sim's back-pressure every frame the camera
// published reaches the memory, nobody waits out a timeout, and two runs of the same seeds give
// the same outcomes and the same memory op streams, bit for bit.
TEST(Cli, TwoRunsOfTheSameSeedsAreIdenticalAndLoseNoFrame) {
  std::string log_a, log_b;
  const auto a = RunJson({"--seeds", "1-2"}, &log_a);
  const auto b = RunJson({"--seeds", "1-2"}, &log_b);
  ASSERT_TRUE(a.is_object() && b.is_object());
  ASSERT_EQ(a["episodes"].size(), 2u);
  ASSERT_EQ(b["episodes"].size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    const auto &x = a["episodes"][k], &y = b["episodes"][k];
    EXPECT_EQ(x["success"], y["success"]) << x.dump() << "\n" << y.dump();
    EXPECT_EQ(x["percent_complete"], y["percent_complete"]);
    EXPECT_EQ(x["sim_steps"], y["sim_steps"]);
    EXPECT_EQ(x["travel_m"], y["travel_m"]);
    EXPECT_EQ(x["memory_updates"], y["memory_updates"]);
    EXPECT_EQ(x["op_stream_hash"], y["op_stream_hash"]);
    EXPECT_GT(x["memory_updates"].get<int>(), 0);
  }
  for (const auto* run : {&a, &b}) {
    const auto& p = (*run)["pipeline"];
    EXPECT_GT(p["frames_published"].get<int>(), 50) << p.dump();
    // Every frame published to a matched memory was consumed (one published before any reader
    // matched, the start-up view, reaches nobody and is counted apart).
    EXPECT_EQ(p["frames_published"].get<int>() - p["frames_published_without_reader"].get<int>(),
              p["frames_consumed_by_memory"].get<int>()) << p.dump();
    EXPECT_LE(p["frames_published_without_reader"].get<int>(), 1) << p.dump();
    EXPECT_EQ(p["frames_lost"], 0) << p.dump();
    EXPECT_EQ(p["frames_dropped"], 0) << p.dump();
    EXPECT_EQ(p["memory_ack_timeouts"], 0) << p.dump();
    EXPECT_EQ(p["planner_memory_wait_timeouts"], 0) << p.dump() << "\n" << (run == &a ? log_a : log_b);
  }
}

TEST(Cli, RunRefusesBadArgumentsWithStatus2) {
  for (const auto& args : std::vector<std::vector<std::string>>{{"run", "--mode", "bogus"},
                                                               {"run", "--seeds", "18446744073709551614-18446744073709551615"},
                                                               {"run", "--seeds", "5-3"},
                                                               {"run", "--domain", "x"},
                                                               {"bench", "tasks", "--detectors", "psychic"}}) {
    auto p = RunMnemo(args);
    std::string joined;
    for (const auto& a : args) joined += a + " ";
    EXPECT_EQ(p->Wait(30s).value_or(-1), 2) << joined;
  }
}

// mnemo run with the feedback service: every episode is stored once, complete, as a tree whose
// nodes are the steps the run printed, and the database answers the README's queries.
TEST(Cli, RunStoresEveryEpisodeInTheFeedbackDatabase) {
  const std::string db = test::TempDir("run_feedback") + "/feedback.db";
  const auto j = RunJson({"--seeds", "4-5", "--db", db});
  ASSERT_TRUE(j.is_object());
  ASSERT_EQ(j["episodes"].size(), 2u);
  EXPECT_EQ(j["feedback_db"], db);
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  for (const auto& e : j["episodes"]) {
    ASSERT_TRUE(e["feedback_record"].is_object()) << e.dump();
    sqlite3_stmt* q = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(h, "SELECT complete, success, steps, (SELECT COUNT(*) FROM steps s WHERE s.episode_id = e.episode_id) "
                                    "FROM episodes e WHERE episode_id = ?", -1, &q, nullptr), SQLITE_OK);
    const std::string id = e["episode"];
    sqlite3_bind_text(q, 1, id.c_str(), -1, SQLITE_TRANSIENT);
    ASSERT_EQ(sqlite3_step(q), SQLITE_ROW) << id << " not stored";
    EXPECT_EQ(sqlite3_column_int(q, 0), 1) << id << " stored as incomplete";
    EXPECT_EQ(sqlite3_column_int(q, 1) != 0, e["success"].get<bool>()) << id;
    EXPECT_EQ(sqlite3_column_int(q, 2), e["feedback_record"]["nodes"].get<int>()) << id;
    EXPECT_EQ(sqlite3_column_int(q, 3), e["feedback_record"]["nodes"].get<int>()) << id;
    EXPECT_GT(sqlite3_column_int(q, 2), 0) << id;
    EXPECT_NE(sqlite3_step(q), SQLITE_ROW) << id << " stored twice";
    sqlite3_finalize(q);
  }
  sqlite3_close(h);
}

// mnemo run --learn: the trainer fits likelihoods from the run's own stored episodes and the
// planner takes each new version up from its next episode.
TEST(Cli, RunWithLearnPlansLaterEpisodesWithTheTrainersVersions) {
  const auto j = RunJson({"--seeds", "0-2", "--learn"});
  ASSERT_TRUE(j.is_object());
  ASSERT_EQ(j["episodes"].size(), 3u);
  EXPECT_EQ(j["episodes"][0]["policy_version"], 0);  // nothing learned before the first episode
  uint32_t last = 0;
  for (const auto& e : j["episodes"]) {
    EXPECT_GE(e["policy_version"].get<uint32_t>(), last) << e.dump();  // versions only move forward
    last = e["policy_version"].get<uint32_t>();
    EXPECT_TRUE(e["feedback_record"].is_object()) << e.dump();
  }
  EXPECT_GE(last, 1u) << "the planner never used a learned version";
}

// memory.follow_policy: the memory takes the label model of each policy the trainer publishes
// (the real processes; the versions come from the run's own episodes).
TEST(Cli, RunWithLearnAndFollowPolicyGivesTheMemoryTheTrainersLabelModel) {
  const auto j = RunJson({"--seeds", "0-2", "--learn", "--set", "memory.follow_policy=true"});
  ASSERT_TRUE(j.is_object());
  ASSERT_EQ(j["episodes"].size(), 3u);
  EXPECT_GE(j["pipeline"]["memory_policy_version"].get<int64_t>(), 1) << j["pipeline"].dump();
  EXPECT_EQ(j["pipeline"]["memory_policies_rejected"].get<int64_t>(), 0) << j["pipeline"].dump();
  // Without it, the memory never reads a policy.
  const auto plain = RunJson({"--seeds", "0-0", "--learn"});
  ASSERT_TRUE(plain.is_object());
  EXPECT_EQ(plain["pipeline"]["memory_policy_version"].get<int64_t>(), 0) << plain["pipeline"].dump();
}

// Demonstrations: a run with the demonstrator planner fills a feedback database; a trainer started
// from it (initial_records) publishes a version learned from it before the first rollout, so the
// first episode of the next run already plans with a learned policy.
TEST(Cli, ATrainerStartsFromDemonstrations) {
  const std::string db = test::TempDir("demos") + "/demonstrations.db";
  const auto demos = RunJson({"--seeds", "0-1", "--db", db, "--set", "planner.demonstrator=true"});
  ASSERT_TRUE(demos.is_object());
  ASSERT_EQ(demos["episodes"].size(), 2u);
  const auto j = RunJson({"--seeds", "2-2", "--learn", "--set", "trainer.initial_records=" + db});
  ASSERT_TRUE(j.is_object());
  ASSERT_EQ(j["episodes"].size(), 1u);
  EXPECT_GE(j["episodes"][0]["policy_version"].get<int>(), 1) << j["episodes"][0].dump();
}

// bench train, as small as it goes: both samplers run a round through the five services (the
// trainer drawing and handing out the rollouts), the trainer publishes a version learned from it, and the held-out evaluation reports it beside the
// uniform and privileged-count baselines.
TEST(Cli, BenchTrainRunsARoundOfEachSamplerAndEvaluatesItsVersion) {
  Subprocess::Options o;
  o.argv = {test::BinaryPath("mnemo"), "bench", "train", "--rounds", "1", "--round-episodes", "2",
            "--train-seeds", "200-201", "--eval-seeds", "300-300"};
  std::string error;
  auto p = Subprocess::Start(o, &error);
  ASSERT_TRUE(p) << error;
  ASSERT_EQ(p->Wait(std::chrono::seconds(280)).value_or(-1), 0) << Joined(p->Lines());
  const auto j = JsonOf(p->Lines());
  ASSERT_TRUE(j.is_object()) << Joined(p->Lines());
  EXPECT_EQ(j["held_out_baselines"]["uniform"]["episodes"], 1);
  // From demonstrations: both training homes demonstrated, the trainer's version 1 learned from
  // them before any rollout (round 0), then a DDAFT round.
  EXPECT_EQ(j["demonstrations"]["episodes"], 2) << j.dump();
  ASSERT_EQ(j["demonstrations_ddaft"]["rounds"].size(), 2u) << j.dump();
  EXPECT_EQ(j["demonstrations_ddaft"]["rounds"][0]["rollouts"], 0);
  EXPECT_EQ(j["demonstrations_ddaft"]["rounds"][0]["policy_version"], 1);
  EXPECT_GT(j["demonstrations_ddaft"]["rounds"][0]["model_counts"].get<int>(), 0) << "nothing learned from the demonstrations";
  EXPECT_EQ(j["demonstrations_ddaft"]["rounds"][1]["policy_version"], 2);
  EXPECT_TRUE(j["summary"]["epm_table3_ordering"]["holds"].is_boolean()) << j["summary"].dump();
  EXPECT_EQ(j["held_out_baselines"]["privileged_count"]["episodes"], 1);
  for (const char* s : {"ddaft", "uniform"}) {
    ASSERT_EQ(j[s]["rounds"].size(), 1u) << j.dump();
    const auto& r = j[s]["rounds"][0];
    EXPECT_EQ(r["rollouts"], 2);
    EXPECT_GE(r["policy_version"].get<int>(), 1);
    EXPECT_GT(r["model_counts"].get<int>(), 0) << "nothing learned from two rollouts";
    EXPECT_EQ(r["held_out"]["episodes"], 1);
    EXPECT_GT(j[s]["rollouts_per_minute"].get<double>(), 0);
    // The trainer process drew and handed out the rollouts, as in mnemo run --learn.
    EXPECT_EQ(j[s]["episodes_handed_out_by"], std::string("trainer (") + s + " sampling)");
    // Every rollout ran the policy it was handed out for, and the pipeline's counters are there.
    EXPECT_EQ(j[s]["stale_policy_rollouts"], 0) << j[s].dump();
    EXPECT_EQ(j[s]["pipeline"]["frames_lost"], 0) << j[s]["pipeline"].dump();
    EXPECT_GT(j[s]["pipeline"]["frames_consumed_by_memory"].get<int>(), 0) << j[s]["pipeline"].dump();
  }
}

// Many rollout workers: two simulated robots (two camera_source processes) share one memory and
// one planner (multi-tenant), one feedback collector and one trainer, and both robots' episodes
// complete side by side; every service's CPU and memory is reported.
void ExpectScaleRows(const std::string& deployment) {
  Subprocess::Options o;
  o.argv = {test::BinaryPath("mnemo"), "bench", "scale", "--workers", "1", "2", "--episodes", "2", "--deployment", deployment};
  std::string error;
  auto p = Subprocess::Start(o, &error);
  ASSERT_TRUE(p) << error;
  ASSERT_EQ(p->Wait(std::chrono::seconds(200)).value_or(-1), 0) << Joined(p->Lines());
  const auto j = JsonOf(p->Lines());
  ASSERT_TRUE(j.is_object() && j["by_workers"].size() == 2) << Joined(p->Lines());
  for (int k = 0; k < 2; ++k) {
    const auto& r = j["by_workers"][k];
    const int workers = k + 1;
    EXPECT_EQ(r["workers"], workers);
    EXPECT_EQ(r["episodes"], 2) << r.dump();  // the same two homes at each worker count
    EXPECT_EQ(r["unfinished"], 0) << r.dump();
    EXPECT_EQ(r["max_planners_per_robot"], 1) << r.dump();
    EXPECT_GT(r["episodes_per_minute"].get<double>(), 0);
    const double cores = j["config"]["cores"].get<double>();
    EXPECT_DOUBLE_EQ(r["episodes_per_minute_per_core"].get<double>(), r["episodes_per_minute"].get<double>() / cores);
    EXPECT_NEAR(r["episodes_per_cpu_minute"].get<double>(), 60.0 * 2 / r["cpu_s_total"].get<double>(), 1e-9) << r.dump();
    // Counted over every camera_source and memory: each frame published was consumed.
    EXPECT_EQ(r["pipeline"]["frames_lost"], 0) << r["pipeline"].dump();
    EXPECT_GT(r["pipeline"]["frames_published"].get<int>(), 0) << r["pipeline"].dump();
    EXPECT_EQ(r["services"]["camera_source"]["processes"], workers);
    const int tenants = deployment == "shared" ? 1 : workers;
    EXPECT_EQ(r["services"]["memory"]["processes"], tenants);
    EXPECT_EQ(r["services"]["planner"]["processes"], tenants);
    for (const char* s : {"memory", "planner", "feedback", "trainer"}) {
      if (std::string(s) == "feedback" || std::string(s) == "trainer") {
        EXPECT_EQ(r["services"][s]["processes"], 1) << s;
      }
      EXPECT_GT(r["services"][s]["rss_mb"].get<double>(), 0) << s;
    }
    for (const char* s : {"camera_source", "memory", "planner"}) EXPECT_GT(r["services"][s]["cpu_s"].get<double>(), 0) << s;
  }
}

TEST(Cli, BenchScaleRunsTwoRobotsAgainstOneMemoryPlannerFeedbackAndTrainer) { ExpectScaleRows("shared"); }

// The rollout-worker pods' layout: each robot with a memory and planner of its own (config
// `robots`), all on one domain; a planner that also took the other robot's task would show as a
// second writer of that robot's actions (measured without the setting: 2).
TEST(Cli, BenchScaleRunsTwoWorkersEachWithItsOwnMemoryAndPlanner) { ExpectScaleRows("per-worker"); }

// A batch that fails part-way still prints its summary: the episodes done, why it stopped, the
// homes not run; and it exits non-zero.
TEST(Cli, AFailedBatchPrintsItsSummaryAndExitsNonZero) {
  Subprocess::Options o;
  o.argv = {test::BinaryPath("mnemo"), "run", "--seeds", "0-2", "--db", "", "--report", "", "--episode-timeout", "2",
            // a planner that serves another robot: robot_0's task is never taken up
            "--set", "planner.robots=robot_9"};
  std::string error;
  auto p = Subprocess::Start(o, &error);
  ASSERT_TRUE(p) << error;
  ASSERT_EQ(p->Wait(std::chrono::seconds(120)).value_or(-1), 1) << Joined(p->Lines());
  const auto j = JsonOf(p->Lines());
  ASSERT_TRUE(j.is_object()) << Joined(p->Lines());
  ASSERT_TRUE(j.contains("failed")) << j.dump();
  EXPECT_NE(j["failed"]["error"].get<std::string>().find("did not finish in 2 s"), std::string::npos) << j["failed"].dump();
  EXPECT_EQ(j["failed"]["episodes_done"], j["episodes"].size());
  EXPECT_FALSE(j["failed"]["homes_not_run"].empty()) << j.dump();  // the one that timed out, at least
  EXPECT_TRUE(j["pipeline"].is_object());
}

// The exploration tour: memory scored against the ground truth after touring every room.
TEST(Cli, RunExploreTourBuildsAMemoryOfTheHome) {
  const auto j = RunJson({"--seeds", "3-3", "--mode", "explore"});
  ASSERT_TRUE(j.is_object());
  ASSERT_EQ(j["episodes"].size(), 1u);
  const auto& e = j["episodes"][0];
  EXPECT_EQ(e["failed_steps"], 0);
  EXPECT_GT(e["last_frame_seq"].get<int>(), 10);
  EXPECT_GT(e["objects_observed"].get<int>(), 0);
  ASSERT_TRUE(e["memory"].is_object()) << e.dump();
  EXPECT_GE(e["memory"]["node_f1"].get<double>(), 0.6);
  EXPECT_EQ(j["pipeline"]["frames_lost"], 0);
}

TEST(Cli, ServicesRefuseBadConfigsWithStatus2) {
  for (const auto& [bin, arg] : std::vector<std::pair<std::string, std::string>>{
           {"planner", "strategy=oracle"}, {"planner", "likelihood=psychic"}, {"memory", "min_sightings=0"},
           {"memory", "merge_codetected_frames=0"}, {"planner", "all_second_look_share=1.5"}}) {
    Subprocess::Options o;
    o.argv = {test::BinaryPath(bin), "--set", arg};
    std::string error;
    auto p = Subprocess::Start(o, &error);
    ASSERT_TRUE(p) << error;
    EXPECT_EQ(p->Wait(std::chrono::seconds(30)).value_or(-1), 2) << bin << " " << arg;
    std::string out;
    for (const auto& l : p->Lines()) out += l;
    EXPECT_NE(out.find(arg.substr(0, arg.find('='))), std::string::npos) << out;
  }
}

// The main job ends with a report a person can open: metrics, curves and maps in one offline
// page, the same numbers in report.json. Headless Chromium (Debian's) loads the page: every map
// loads, and the rendered page is a picture, not a blank.
// An exploration tour has no task to judge: its report holds the memory's scores, the path and the
// map, and no PARTNR rows.
TEST(Cli, AnExplorationRunWritesItsReportToo) {
  const std::string dir = test::TempDir("explore_report") + "/report";
  const auto j = RunJson({"--mode", "explore", "--seeds", "0-0", "--report", dir});
  ASSERT_TRUE(j.is_object());
  std::ifstream in(dir + "/report.json");
  ASSERT_TRUE(in) << dir << "/report.json missing";
  const auto report = nlohmann::json::parse(in);
  EXPECT_EQ(report["mode"], "explore");
  EXPECT_EQ(report["episodes"], j["episodes"]);
  const cv::Mat map = cv::imread(dir + "/maps/episode1_home0.png");
  ASSERT_FALSE(map.empty());
  int path_px = 0;
  for (int r = 0; r < map.rows; ++r) {
    for (int c = 0; c < map.cols; ++c) path_px += map.at<cv::Vec3b>(r, c) == cv::Vec3b(0, 140, 255);
  }
  EXPECT_GT(path_px, 200) << "the tour's path is not on the map";
  std::ifstream page(dir + "/index.html");
  std::stringstream html;
  html << page.rdbuf();
  const double f1 = j["episodes"][0]["memory"]["node_f1"].get<double>();
  char shown[64];
  std::snprintf(shown, sizeof shown, "memory node F1</td><td class=n>%.2f", f1);
  EXPECT_NE(html.str().find(shown), std::string::npos) << "the page does not show the run's node F1 " << f1;
  EXPECT_EQ(html.str().find(">success</td>"), std::string::npos) << "an exploration has no success row";
}

TEST(Cli, RunEndsWithAReportThatRendersInHeadlessChromium) {
  const std::string dir = test::TempDir("report") + "/report";
  const auto j = RunJson({"--seeds", "0-1", "--db", "", "--report", dir});
  ASSERT_TRUE(j.is_object());
  std::ifstream in(dir + "/report.json");
  ASSERT_TRUE(in) << dir << "/report.json missing";
  const auto report = nlohmann::json::parse(in);
  EXPECT_EQ(report["partnr"], j["partnr"]);
  ASSERT_EQ(report["episodes"].size(), 2u);
  for (int k = 0; k < 2; ++k) {
    EXPECT_TRUE(report["episodes"][k]["memory"].is_object()) << "no memory F1 for episode " << k;
    const cv::Mat map = cv::imread(dir + "/maps/episode" + std::to_string(k + 1) + "_home" + std::to_string(k) + ".png");
    ASSERT_FALSE(map.empty()) << "map " << k;
    // The robot's path is on it (its orange, BGR 0,140,255), and more than a few pixels of it.
    int path_px = 0;
    for (int r = 0; r < map.rows; ++r) {
      for (int c = 0; c < map.cols; ++c) path_px += map.at<cv::Vec3b>(r, c) == cv::Vec3b(0, 140, 255);
    }
    EXPECT_GT(path_px, 200) << "map " << k << " shows no path";
  }
  // Chromium: every image loaded (the page's own check, in its DOM), then a screenshot.
  const std::string url = "file://" + dir + "/index.html";
  const std::string profile = test::TempDir("chromium-profile");
  auto chromium = [&](std::vector<std::string> extra) {
    Subprocess::Options o;
    o.argv = {"/usr/bin/chromium", "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
              "--user-data-dir=" + profile};
    o.argv.insert(o.argv.end(), extra.begin(), extra.end());
    o.argv.push_back(url);
    std::string error;
    auto p = Subprocess::Start(o, &error);
    EXPECT_TRUE(p) << error;
    EXPECT_EQ(p ? p->Wait(90s).value_or(-1) : -1, 0);
    return p;
  };
  auto dom = chromium({"--dump-dom"});
  ASSERT_TRUE(dom);
  EXPECT_NE(Joined(dom->Lines()).find("data-images-loaded=\"2/2\""), std::string::npos)
      << "not every map loaded in Chromium";
  const std::string shot = dir + "/screenshot.png";
  auto s = chromium({"--window-size=1200,2400", "--screenshot=" + shot});
  ASSERT_TRUE(s);
  const cv::Mat page = cv::imread(shot);
  ASSERT_FALSE(page.empty()) << "no screenshot";
  int ink = 0, path_px = 0;
  for (int r = 0; r < page.rows; ++r) {
    for (int c = 0; c < page.cols; ++c) {
      const auto& p = page.at<cv::Vec3b>(r, c);
      ink += p[0] < 200 || p[1] < 200 || p[2] < 200;
      path_px += std::abs(p[0] - 0) < 30 && std::abs(p[1] - 140) < 30 && p[2] > 220;
    }
  }
  EXPECT_GT(ink, page.rows * page.cols / 50) << "the rendered report is (nearly) blank";
  EXPECT_GT(path_px, 100) << "no map (robot path) in the rendered page";
}

// `mnemo eval` scores episodes already run, from a recording of the judge's verdicts and from the
// feedback database, and both agree with what `mnemo run` printed.
TEST(Cli, EvalScoresARunFromItsRecordingAndItsDatabaseAlike) {
  const std::string dir = test::TempDir("eval");
  const std::string domain = std::to_string(test::TestDomain());
  auto rec = RunMnemo({"record", "-o", dir + "/run.mcap", "--domain", domain, "--topic", "mnemo/feedback/task"});
  ASSERT_TRUE(rec->WaitForLine("recording 1 topic", 30s));
  const auto run = RunJson({"--seeds", "0-1", "--db", dir + "/feedback.db"});
  ASSERT_TRUE(run.is_object());
  rec->Signal(SIGINT);
  ASSERT_EQ(rec->Wait(30s).value_or(-1), 0);
  for (const std::vector<std::string>& source : {std::vector<std::string>{"--recording", dir + "/run.mcap"},
                                                 std::vector<std::string>{"--db", dir + "/feedback.db"}}) {
    std::vector<std::string> args = {"eval"};
    args.insert(args.end(), source.begin(), source.end());
    auto p = RunMnemo(args);
    ASSERT_EQ(p->Wait(60s).value_or(-1), 0) << Joined(p->Lines());
    const auto j = JsonOf(p->Lines());
    ASSERT_TRUE(j.is_object()) << Joined(p->Lines());
    EXPECT_EQ(j["partnr"]["episodes"], 2) << source[0];
    EXPECT_DOUBLE_EQ(j["partnr"]["success_rate"]["mean"].get<double>(), run["partnr"]["success_rate"]["mean"].get<double>());
    EXPECT_DOUBLE_EQ(j["partnr"]["sim_steps"].get<double>(), run["partnr"]["sim_steps"].get<double>()) << source[0];
    EXPECT_DOUBLE_EQ(j["partnr"]["percent_complete"]["mean"].get<double>(),
                     run["partnr"]["percent_complete"]["mean"].get<double>());
  }
  for (const std::vector<std::string>& bad : {std::vector<std::string>{"eval"},
                                              std::vector<std::string>{"eval", "--db", dir + "/missing.db"},
                                              std::vector<std::string>{"eval", "--db", dir + "/feedback.db", "--recording",
                                                                       dir + "/run.mcap"}}) {
    auto p = RunMnemo(bad);
    EXPECT_EQ(p->Wait(30s).value_or(-1), 2) << Joined(p->Lines());
  }
}

// `mnemo export --recording`: a run recorded with its compressed frames becomes EPM update rows
// for fine-tuning a VLM. Every row's prompt is the vlm proposer's request for its frame (the
// memory before the frame as its text), its answer reads with the proposer's op parser and
// refers only to entities of that memory and pixels of its image, and its image is the frame.
TEST(Cli, ExportTurnsARecordedRunIntoEpmRowsTheVlmProposersParserReads) {
  const std::string dir = test::TempDir("export_epm");
  const std::string domain = std::to_string(test::TestDomain());
  const std::string mcap = dir + "/run.mcap", db = dir + "/feedback.db";
  auto rec = RunMnemo({"record", "-o", mcap, "--domain", domain, "--topic", "mnemo/camera/frames_compressed", "--topic",
                       "mnemo/memory/updates", "--topic", "mnemo/memory/state"});
  ASSERT_TRUE(rec->WaitForLine("recording 3 topic", 30s)) << Joined(rec->Lines());
  std::string log;
  const auto run = RunJson({"--seeds", "1-1", "--db", db, "--set", "camera_source.publish_compressed=true"}, &log);
  ASSERT_TRUE(run.is_object() && run["episodes"].size() == 1u) << log;
  rec->Signal(SIGINT);
  ASSERT_EQ(rec->Wait(30s).value_or(-1), 0) << Joined(rec->Lines());

  auto p = RunMnemo({"export", "--db", db, "--out", dir + "/ds", "--recording", mcap});
  ASSERT_EQ(p->Wait(120s).value_or(-1), 0) << Joined(p->Lines());
  const auto j = JsonOf(p->Lines());
  ASSERT_TRUE(j.is_object()) << Joined(p->Lines());
  const auto& e = j["epm"];
  std::printf("epm: %s\n", e.dump().c_str());
  const int rows = e["rows"], updates = e["memory_updates"];
  // The run's episode, and camera_source's idle start-up view ("episode_0", which no record
  // holds) when the recorder matched in time to hear its frames.
  const std::string episode = run["episodes"][0]["episode"];
  EXPECT_GE(e["episodes"], 1);
  EXPECT_LE(e["episodes_without_record"].get<int>(), 1);
  int rows_of_the_run = 0;
  EXPECT_EQ(rows + e["skipped"]["no_frame"].get<int>() + e["skipped"]["no_memory_before"].get<int>(), updates);
  // Frames and states are best effort and keep-last for a recorder: a few may be lost under
  // load, never most.
  EXPECT_GT(rows, updates * 3 / 4) << e.dump();

  std::ifstream in(dir + "/ds/epm.jsonl");
  std::string line;
  int n = 0, corrected = 0, images_checked = 0;
  std::set<std::string> images;
  while (std::getline(in, line)) {
    ++n;
    const auto r = nlohmann::json::parse(line);
    if (r.contains("images")) images.insert(r["images"][0].get<std::string>());
    for (const char* key : {"episode_id", "robot_id", "frame_seq", "images", "width", "height", "camera_pose", "intrinsics",
                            "memory_before", "messages", "ops", "ops_as_run", "corrections", "weight", "episode_success"}) {
      ASSERT_TRUE(r.contains(key)) << key << " missing: " << line.substr(0, 300);
    }
    const int w = r["width"], h = r["height"];
    ASSERT_EQ(r["messages"].size(), 3u);
    EXPECT_EQ(r["messages"][0]["role"], "system");
    const auto& user = r["messages"][1];
    ASSERT_EQ(user["role"], "user");
    ASSERT_EQ(user["content"].size(), 2u);
    EXPECT_EQ(user["content"][0]["type"], "image");
    const std::string text = user["content"][1]["text"];
    const std::string memory_before = r["memory_before"];
    EXPECT_NE(text.find("Memory:\n" + memory_before + "\nOperations:"), std::string::npos) << text;
    EXPECT_EQ(r["messages"][2]["content"][0]["text"], r["ops"]);
    // The answer, as the vlm proposer parses a reply.
    std::vector<memory::Op> ops;
    std::string why;
    ASSERT_TRUE(memory::ParseOps(r["ops"].get<std::string>(), &ops, &why)) << why << ": " << r["ops"];
    std::set<uint32_t> ids;
    std::istringstream mem(memory_before);
    for (std::string l; std::getline(mem, l);) {
      if (const size_t colon = l.find(':'); colon != std::string::npos && l != "(empty)") ids.insert(std::stoul(l.substr(0, colon)));
    }
    for (const auto& op : ops) {
      if (op.kind == memory::OpKind::kUpdate || op.kind == memory::OpKind::kRemove) {
        EXPECT_TRUE(ids.count(op.id)) << "op on entity " << op.id << " not in the memory before: " << r["ops"];
      }
      if (op.kind == memory::OpKind::kAdd || op.kind == memory::OpKind::kUpdate) {
        EXPECT_TRUE(op.u >= 0 && op.u < w && op.v >= 0 && op.v < h) << r["ops"];
      }
    }
    // The geometric proposer adds only what a detector reported: the prompt shows those boxes.
    if (r["ops"].get<std::string>().rfind("Add", 0) == 0) {
      EXPECT_EQ(text.find("Detections: none"), std::string::npos) << text;
    }
    const bool same = r["ops"] == r["ops_as_run"];
    corrected += !same;
    EXPECT_EQ(same, r["corrections"]["relabelled"] == 0 && r["corrections"]["dropped"] == 0) << line.substr(0, 300);
    EXPECT_GT(r["weight"].get<double>(), 0);
    EXPECT_EQ(r["episode_success"].is_boolean(), r["episode_id"] == episode) << line.substr(0, 300);
    rows_of_the_run += r["episode_id"] == episode;
    if (n % 10 == 1) {  // the image is the frame
      const cv::Mat img = cv::imread(dir + "/ds/" + r["images"][0].get<std::string>());
      ASSERT_FALSE(img.empty()) << r["images"][0];
      EXPECT_EQ(img.cols, w);
      EXPECT_EQ(img.rows, h);
      ++images_checked;
    }
  }
  EXPECT_EQ(n, rows);
  EXPECT_GT(rows_of_the_run, rows * 3 / 4);
  // Exactly the rows' images are written: none for frames that ended in no row.
  size_t files = 0;
  for (const auto& f : std::filesystem::directory_iterator(dir + "/ds/epm_frames")) {
    ++files;
    EXPECT_TRUE(images.count("epm_frames/" + f.path().filename().string())) << f.path() << " is in no row";
  }
  EXPECT_EQ(files, images.size());
  EXPECT_EQ(corrected > 0, e["ops_relabelled"].get<int>() + e["ops_dropped"].get<int>() > 0);
  std::printf("%d rows, %d corrected by feedback, %d images read\n", n, corrected, images_checked);

  // A file that is no recording: refused, naming it.
  std::ofstream(dir + "/not.mcap") << "not a recording";
  auto bad = RunMnemo({"export", "--db", db, "--out", dir + "/ds2", "--recording", dir + "/not.mcap"});
  EXPECT_EQ(bad->Wait(30s).value_or(-1), 2);
  EXPECT_NE(Joined(bad->Lines()).find("not.mcap"), std::string::npos) << Joined(bad->Lines());
}

// `mnemo up` keeps the stack running; `mnemo task` gives it tasks one at a time, in words, and
// prints the judge's verdict.
TEST(Cli, UpKeepsTheStackRunningAndTaskGivesItTasksInWords) {
  const std::string domain = std::to_string(test::TestDomain());
  auto up = RunMnemo({"up", "--domain", domain, "--db", "", "--detector", "gt"});
  ASSERT_TRUE(up->WaitForLine("mnemo-ready stack", 90s)) << Joined(up->Lines());
  struct Case {
    const char* home;
    const char* instruction;
    const char* goal;
  };
  for (const Case& c : {Case{"0", "Move the toilet paper to the counter top.", "on(ToiletPaper, CounterTop)"},
                        Case{"1", "put all the bowls on the TV stand", "on(Bowl*, TVStand)"}}) {
    auto t = RunMnemo({"task", c.instruction, "--home", c.home, "--domain", domain});
    ASSERT_EQ(t->Wait(200s).value_or(-1), 0) << Joined(t->Lines());
    const auto j = JsonOf(t->Lines());
    ASSERT_TRUE(j.is_object()) << Joined(t->Lines());
    EXPECT_EQ(j["goal"], c.goal);
    EXPECT_TRUE(j["success"].is_boolean());
    EXPECT_GT(j["sim_steps"].get<int>(), 0);
  }
  auto bad = RunMnemo({"task", "Move the unicorn to the bed.", "--home", "1", "--domain", domain});
  EXPECT_EQ(bad->Wait(30s).value_or(-1), 2);
  EXPECT_NE(Joined(bad->Lines()).find("unicorn"), std::string::npos);
  up->Signal(SIGINT);
  EXPECT_EQ(up->Wait(60s).value_or(-1), 0) << Joined(up->Lines());
}

// The launcher restarts a service that dies (with a log line), and the stack goes on taking tasks.
TEST(Cli, UpRestartsAServiceThatDiesAndStillTakesTasks) {
  const std::string domain = std::to_string(test::TestDomain());
  auto up = RunMnemo({"up", "--domain", domain, "--db", "", "--detector", "gt"});
  ASSERT_TRUE(up->WaitForLine("mnemo-ready stack", 90s)) << Joined(up->Lines());
  const pid_t planner = ChildNamed(up->pid(), "planner");
  ASSERT_GT(planner, 0) << "no planner process under mnemo up";
  kill(planner, SIGKILL);
  std::string line;
  ASSERT_TRUE(up->WaitForLine("restarted planner", 60s, &line)) << Joined(up->Lines());
  EXPECT_NE(Joined(up->Lines()).find("planner exited (status 137); restarting it in 0.5 s"), std::string::npos);
  auto t = RunMnemo({"task", "Move the toilet paper to the counter top.", "--home", "0", "--domain", domain,
                     "--timeout", "60"});
  ASSERT_EQ(t->Wait(200s).value_or(-1), 0) << Joined(t->Lines()) << "\nmnemo up:\n" << Joined(up->Lines());
  EXPECT_TRUE(JsonOf(t->Lines())["success"].is_boolean());
  up->Signal(SIGINT);
  EXPECT_EQ(up->Wait(60s).value_or(-1), 0) << Joined(up->Lines());
}

// Faults mid-batch: a batch of two episodes on `mnemo up`; during the first, after its second
// step, one service is killed with SIGKILL. The launcher restarts it; the first episode ends with
// the judge's verdict or a reason; the second completes; the feedback database holds each episode
// exactly once (episode_id is its primary key), the second complete. Every service announces a 2 s
// lease, so that peers drop the dead process quickly (deployment note in the README).
void KillMidBatch(const std::string& service) {
  const std::string domain = std::to_string(test::TestDomain());
  const std::string dir = test::TempDir("fault_" + service);
  const std::string db = dir + "/feedback.db";
  std::vector<std::string> up_args = {"up", "--domain", domain, "--db", db, "--detector", "gt",
                                      "--set", "memory.state_dir=" + dir + "/memory"};
  for (const char* s : {"camera_source", "memory", "planner", "feedback"}) {
    up_args.insert(up_args.end(), {"--set", std::string(s) + ".service.dds.lease_duration_s=2"});
  }
  if (service == "memory" || service == "feedback") up_args.insert(up_args.end(), {"--log-level", "info"});  // to see it resume
  auto up = RunMnemo(up_args);
  ASSERT_TRUE(up->WaitForLine("mnemo-ready stack", 90s)) << Joined(up->Lines());
  auto first = RunMnemo({"task", "Move the toilet paper to the counter top.", "--home", "0", "--domain", domain,
                         "--timeout", "60"});
  ASSERT_TRUE(first->WaitForLine("step 1 ", 90s)) << Joined(first->Lines());
  const pid_t victim = ChildNamed(up->pid(), service);
  ASSERT_GT(victim, 0) << "no " << service << " under mnemo up";
  kill(victim, SIGKILL);
  ASSERT_TRUE(up->WaitForLine("restarted " + service, 60s)) << Joined(up->Lines());
  const int first_rc = first->Wait(150s).value_or(-1);
  std::string first_id;
  if (first_rc == 0) {
    first_id = JsonOf(first->Lines())["episode"].get<std::string>();
  } else {
    EXPECT_EQ(first_rc, 1) << Joined(first->Lines());
    std::smatch m;
    const std::string out = Joined(first->Lines());
    ASSERT_TRUE(std::regex_search(out, m, std::regex(R"(mnemo task: (\S+) did not finish)"))) << out;
    first_id = m[1];
  }
  auto second = RunMnemo({"task", "Move the toilet paper to the counter top.", "--home", "0", "--domain", domain,
                          "--timeout", "120"});
  ASSERT_EQ(second->Wait(200s).value_or(-1), 0) << Joined(second->Lines()) << "\nmnemo up:\n" << Joined(up->Lines());
  const auto verdict = JsonOf(second->Lines());
  EXPECT_TRUE(verdict["success"].is_boolean()) << Joined(second->Lines());
  const std::string second_id = verdict["episode"].get<std::string>();
  if (service == "memory") {
    EXPECT_NE(Joined(up->Lines()).find("resumed memory of robot_0"), std::string::npos) << Joined(up->Lines());
  }

  // Both episodes are committed within the collector's grace (5 s after the verdict, or after the
  // next episode began for one that never got its verdict). A commit to another process's SQLite
  // file has no event to wait on: the database is polled, with a deadline.
  struct Row {
    int complete = -1;
    std::string reason;
  };
  auto lookup = [&](const std::string& id) {
    Row r;
    sqlite3* h = nullptr;
    if (sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
      sqlite3_close(h);
      return r;
    }
    sqlite3_stmt* q = nullptr;
    if (sqlite3_prepare_v2(h, "SELECT complete, COALESCE(incomplete_reason, '') FROM episodes WHERE episode_id = ?", -1, &q,
                           nullptr) == SQLITE_OK) {
      sqlite3_bind_text(q, 1, id.c_str(), -1, SQLITE_TRANSIENT);
      if (sqlite3_step(q) == SQLITE_ROW) {
        r.complete = sqlite3_column_int(q, 0);
        r.reason = reinterpret_cast<const char*>(sqlite3_column_text(q, 1));
      }
    }
    sqlite3_finalize(q);
    sqlite3_close(h);
    return r;
  };
  Row a, b;
  for (const auto deadline = std::chrono::steady_clock::now() + 60s; std::chrono::steady_clock::now() < deadline;) {
    a = lookup(first_id);
    b = lookup(second_id);
    if (a.complete >= 0 && b.complete >= 0) break;
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_GE(a.complete, 0) << "the episode " << service << " died in was lost";
  EXPECT_TRUE(a.complete == 1 || !a.reason.empty()) << "stored incomplete without a reason";
  if (b.complete != 1) {
    auto health = RunMnemo({"health", "--domain", domain, "--seconds", "3"});
    health->Wait(30s);
    ADD_FAILURE() << "second episode " << second_id << " not stored complete (" << b.complete << ", " << b.reason
                  << ")\nhealth:\n" << Joined(health->Lines()) << "\nmnemo up:\n" << Joined(up->Lines());
  }
  up->Signal(SIGINT);
  EXPECT_EQ(up->Wait(60s).value_or(-1), 0) << Joined(up->Lines());
}

// These failed before the stack's unicast moved off Fast DDS's SHM transport (README, "Restarts
// after SIGKILL"): a restarted collector got 1 event in 64 s in 4 of 9 runs, a restarted planner
// stayed unmatched in a fresh-clone CI run. The memory case then still failed about 1 run in 3
// under load: the camera's data-sharing frames writer stopped delivering after the memory's
// SIGKILL (writes failed, frames reached nobody) until camera_source learnt to re-create it.
TEST(Kill, MemoryKilledMidBatchResumesFromDisk) { KillMidBatch("memory"); }
TEST(Kill, PlannerKilledMidBatchIsRestartedAndTheBatchCompletes) { KillMidBatch("planner"); }
TEST(Kill, CameraSourceKilledMidBatchIsRestartedAndTheBatchCompletes) { KillMidBatch("camera_source"); }
TEST(Kill, FeedbackKilledMidBatchLosesNoEpisodeAndStoresNoneTwice) { KillMidBatch("feedback"); }

// The issue #34 probe: `mnemo run --seeds 0-3` with every default (the 20 s lease), a KILL after
// the second verdict. The dead process's writers stay matched for the whole lease; the restarted
// one must take its robot over at once (core/ownership.h, Participant::Supersedes). Before, a
// restarted camera_source's map was refused by the memory and the planner and never sent again
// (rc 1 after 197 s, no JSON), and a restarted memory's states were foreign to the camera for
// 20 s (two 10 s "did not consume frame" stalls).
void KillMidRun(const std::string& service, int signal = SIGKILL, std::chrono::seconds stopped = 0s) {
  const std::string db = test::TempDir("fault_run_" + service) + "/feedback.db";
  Subprocess::Options o;
  o.argv = {test::BinaryPath("mnemo"), "run", "--domain", std::to_string(test::TestDomain()), "--seeds", "0-3",
            "--gt-detector", "--db", db, "--report", "", "--log-level", "info"};
  std::string error;
  auto run = Subprocess::Start(o, &error);
  ASSERT_TRUE(run) << error;
  ASSERT_TRUE(run->WaitForLine("/home2_task to robot_0", 120s)) << Joined(run->Lines());
  const pid_t victim = ChildNamed(run->pid(), service);
  ASSERT_GT(victim, 0) << "no " << service << " under mnemo run";
  const auto killed = std::chrono::steady_clock::now();
  kill(victim, signal);
  if (signal == SIGSTOP) {
    // Longer than the 20 s lease: its peers drop it, and it must come back into the run.
    std::this_thread::sleep_for(stopped);
    kill(victim, SIGCONT);
  } else {
    ASSERT_TRUE(run->WaitForLine("restarted " + service, 60s)) << Joined(run->Lines());
  }
  ASSERT_EQ(run->Wait(150s).value_or(-1), 0) << Joined(run->Lines());
  const double after_kill_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  const std::string log = Joined(run->Lines());
  std::printf("%s %s mid-run (default lease): the run ended %.1f s later\n", service.c_str(),
              signal == SIGSTOP ? "stopped" : "killed", after_kill_s);
  if (signal == SIGKILL && (service == "camera_source" || service == "memory")) {
    EXPECT_NE(log.find("takes over at once"), std::string::npos) << log;
    EXPECT_EQ(log.find("did not consume frame"), std::string::npos) << "frames stalled after the restart:\n" << log;
  }
  const auto j = JsonOf(run->Lines());
  ASSERT_TRUE(j.is_object()) << log;
  ASSERT_EQ(j["episodes"].size(), 4u) << log;
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(j["episodes"][i]["home_seed"], static_cast<int>(i)) << log;
  // Every home stored complete once: none lost while a service was away, none run twice. A
  // camera_source KILL ends its episode (the world restarts): that attempt is stored too,
  // incomplete with the reason, beside its retry.
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* q = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(h, "SELECT home_seed, COUNT(*), SUM(complete) FROM episodes GROUP BY home_seed", -1, &q, nullptr),
            SQLITE_OK);
  std::map<int, std::pair<int, int>> per_home;
  while (sqlite3_step(q) == SQLITE_ROW) per_home[sqlite3_column_int(q, 0)] = {sqlite3_column_int(q, 1), sqlite3_column_int(q, 2)};
  sqlite3_finalize(q);
  sqlite3_close(h);
  int extra_rows = 0;
  for (int home = 0; home < 4; ++home) {
    EXPECT_EQ(per_home[home].second, 1) << "home " << home << " stored complete " << per_home[home].second << " times\n" << log;
    extra_rows += per_home[home].first - 1;
  }
  // A camera_source killed, or stopped past worker_lost_s, loses its episode in flight: stored
  // incomplete beside its retry.
  EXPECT_LE(extra_rows, service == "camera_source" ? 1 : 0) << log;
}
TEST(Kill, ACameraSourceKilledMidRunWithTheDefaultLeaseIsTakenOverAtOnce) { KillMidRun("camera_source"); }

// bench recovery runs the batch above twice, with no kill and with the memory SIGKILLed at the
// third hand-out, and reads each run's own longest wait for a memory update per episode: the
// killed run's is the restart's, far above a frame's, and only at the home it was killed in.
// bench recovery, one batch per arm: the memory's restart shows as the killed home's wait, and a
// camera_source's as the time from its kill to the memory's first update of the retried home.
TEST(Cli, BenchRecoveryMeasuresTheMemorysAndTheCamerasRestartAgainstABatchWithNoKill) {
  auto p = RunMnemo({"bench", "recovery", "--repeats", "1"});
  ASSERT_TRUE(p);
  ASSERT_EQ(p->Wait(400s).value_or(-1), 0) << Joined(p->Lines());
  const auto j = JsonOf(p->Lines());
  ASSERT_TRUE(j.is_object() && j["arms"].size() == 3) << Joined(p->Lines());
  const auto& none = j["arms"][0];
  const auto& killed = j["arms"][1];
  const auto& camera = j["arms"][2];
  ASSERT_TRUE(none["killed"].is_null() && killed["killed"] == "memory" && camera["killed"] == "camera_source") << j.dump();
  ASSERT_TRUE(none["completed"].get<bool>() && killed["completed"].get<bool>() && camera["completed"].get<bool>()) << j.dump();
  ASSERT_EQ(killed["per_episode"].size(), 4u) << j.dump();
  const double baseline = none["longest_memory_update_wait_s"].get<double>();
  const double restart = killed["per_episode"][2].get<double>();
  EXPECT_GT(restart, 5 * baseline) << j.dump();
  for (int i : {0, 1}) EXPECT_LT(killed["per_episode"][i].get<double>(), restart) << "home " << i << ": before the kill\n" << j.dump();
  ASSERT_TRUE(camera["kill_to_next_episode_update_s"].is_number()) << "no update of the retried home heard\n" << j.dump();
  EXPECT_GT(camera["kill_to_next_episode_update_s"].get<double>(), 5 * baseline) << j.dump();
  EXPECT_TRUE(none["kill_to_next_episode_update_s"].is_null()) << "no kill, no figure\n" << j.dump();
}
TEST(Kill, AMemoryKilledMidRunWithTheDefaultLeaseIsTakenOverAtOnce) { KillMidRun("memory"); }
// The rest of the KILL matrix with the default lease (the trainer's is
// Trainer.AKilledTrainerResumes...): the restarted process is matched at once and the batch
// stores every home once.
TEST(Kill, APlannerKilledMidRunWithTheDefaultLeaseIsRestartedAndTheBatchCompletes) { KillMidRun("planner"); }
TEST(Kill, AFeedbackCollectorKilledMidRunWithTheDefaultLeaseLosesNoEpisode) { KillMidRun("feedback"); }
// SIGSTOP for 30 s, longer than the lease: the collector stores the episode judged meanwhile (the
// journal topics' writers kept its events), and the trainer, whose own stall is not the workers'
// silence, gives nothing back (before: the episode was lost and the batch failed; or home 1 ran
// twice). Both then exit to be restarted (StallWatch, below), the trainer resuming its run from
// its state database.
TEST(Stop, AFeedbackCollectorStoppedLongerThanTheLeaseLosesNoEpisode) { KillMidRun("feedback", SIGSTOP, 30s); }
TEST(Stop, ATrainerStoppedLongerThanTheLeaseRunsNoHomeTwice) { KillMidRun("trainer", SIGSTOP, 30s); }
// The rest of the fault matrix: a camera_source, memory or planner stopped longer than the lease
// comes back into the run (StallWatch restarts it as a new participant: Fast DDS 2.9 did not
// always match a resumed one again, and the run hung), and every home is still stored complete once.
TEST(Stop, ACameraSourceStoppedLongerThanTheLeaseComesBackAndTheBatchCompletes) {
  KillMidRun("camera_source", SIGSTOP, 30s);
}
TEST(Stop, AMemoryStoppedLongerThanTheLeaseComesBackAndTheBatchCompletes) { KillMidRun("memory", SIGSTOP, 30s); }
TEST(Stop, APlannerStoppedLongerThanTheLeaseComesBackAndTheBatchCompletes) { KillMidRun("planner", SIGSTOP, 30s); }

// The trainer hands out mnemo run's episodes. A rollout worker that hangs mid-episode (SIGSTOP:
// its health stops, its process stays) loses its episode: after worker_lost_s the trainer gives
// it back, and once the worker is heard again hands it out again under a new id; the batch
// completes, each home is stored complete exactly once, and the episode given up is stored as
// incomplete with the reason.
TEST(Trainer, AWorkerThatHangsMidEpisodeLosesItToARetryAndTheBatchCompletes) {
  const std::string db = test::TempDir("trainer_hang") + "/feedback.db";
  Subprocess::Options o;
  o.argv = {test::BinaryPath("mnemo"), "run", "--domain", std::to_string(test::TestDomain()), "--seeds", "0-1",
            "--gt-detector", "--db", db, "--report", "", "--set", "trainer.episodes.worker_lost_s=3",
            "--set", "feedback.completion_grace_s=1",
            // Frames paced as a camera's (20 Hz): home 0 then runs seconds past its first step, so
            // the stop lands in it. Unpaced, it could end before the stop (the stop then hit home 1).
            "--set", "camera_source.sim.frame_rate_hz=20"};
  std::string error;
  auto run = Subprocess::Start(o, &error);
  ASSERT_TRUE(run) << error;
  ASSERT_TRUE(run->WaitForLine("step 1 ", 120s)) << Joined(run->Lines());
  const pid_t camera = ChildNamed(run->pid(), "camera_source");
  ASSERT_GT(camera, 0) << "no camera_source under mnemo run";
  kill(camera, SIGSTOP);
  const bool given_back = run->WaitForLine("goes back to be handed out again", 60s);
  kill(camera, SIGCONT);
  ASSERT_TRUE(given_back) << Joined(run->Lines());
  ASSERT_EQ(run->Wait(150s).value_or(-1), 0) << Joined(run->Lines());
  const auto j = JsonOf(run->Lines());
  ASSERT_TRUE(j.is_object()) << Joined(run->Lines());
  EXPECT_EQ(j["episodes_handed_out_by"], "trainer");
  EXPECT_EQ(j["episodes_reassigned"], 1) << Joined(run->Lines());
  ASSERT_EQ(j["episodes"].size(), 2u);
  const std::string first = j["episodes"][0]["episode"];
  EXPECT_EQ(first.substr(first.size() - std::string("home0_task_retry1").size()), "home0_task_retry1") << first;
  EXPECT_EQ(j["episodes"][0]["home_seed"], 0);
  EXPECT_EQ(j["episodes"][1]["home_seed"], 1);
  const std::string given_up = first.substr(0, first.size() - std::string("_retry1").size());
  // The collector stores the given-up episode once the retry began and its grace ran out; a commit
  // to another process's file has no event to wait on, so the database is read once the run ended.
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* q = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(h, "SELECT episode_id, complete, COALESCE(incomplete_reason, '') FROM episodes", -1, &q, nullptr),
            SQLITE_OK);
  std::map<std::string, std::pair<int, std::string>> rows;
  while (sqlite3_step(q) == SQLITE_ROW) {
    rows[reinterpret_cast<const char*>(sqlite3_column_text(q, 0))] = {sqlite3_column_int(q, 1),
                                                                       reinterpret_cast<const char*>(sqlite3_column_text(q, 2))};
  }
  sqlite3_finalize(q);
  sqlite3_close(h);
  std::string all;
  for (const auto& [id, r] : rows) all += id + " " + std::to_string(r.first) + " " + r.second + "\n";
  for (const auto& e : j["episodes"]) {
    ASSERT_TRUE(rows.count(e["episode"])) << e["episode"] << " not stored:\n" << all;
    EXPECT_EQ(rows[e["episode"]].first, 1) << all;
  }
  ASSERT_TRUE(rows.count(given_up)) << "the episode given up was lost:\n" << all;
  // Stored once either way: incomplete when the retry began first; complete when the worker, heard
  // again, finished it before the retry was handed out (under load). Neither the trainer nor
  // mnemo run counts it then: the retry is the rollout.
  if (rows[given_up].first == 0) {
    EXPECT_NE(rows[given_up].second.find("before its verdict"), std::string::npos) << all;
  } else {
    EXPECT_NE(Joined(run->Lines()).find("its verdict does not count"), std::string::npos) << Joined(run->Lines());
  }
}

// The trainer is durable (trainer_store.h): KILLed mid-batch with the default lease, the
// restarted trainer resumes the run from its state database. No home is run twice, no episode id
// is used again, every home is stored complete once, and the policy version only goes up.
TEST(Trainer, AKilledTrainerResumesTheRunWithNoHomeRunTwiceAndNoIdUsedAgain) {
  const std::string db = test::TempDir("trainer_kill") + "/feedback.db";
  Subprocess::Options o;
  o.argv = {test::BinaryPath("mnemo"), "run", "--domain", std::to_string(test::TestDomain()), "--seeds", "0-5",
            "--gt-detector", "--db", db, "--report", "", "--log-level", "info"};
  std::string error;
  auto run = Subprocess::Start(o, &error);
  ASSERT_TRUE(run) << error;
  // Mid-batch: the third home handed out, two records learned and saved.
  ASSERT_TRUE(run->WaitForLine("/home2_task to robot_0", 120s)) << Joined(run->Lines());
  const pid_t trainer = ChildNamed(run->pid(), "trainer");
  ASSERT_GT(trainer, 0) << "no trainer under mnemo run";
  kill(trainer, SIGKILL);
  ASSERT_TRUE(run->WaitForLine("restarted trainer", 60s)) << Joined(run->Lines());
  ASSERT_EQ(run->Wait(240s).value_or(-1), 0) << Joined(run->Lines());
  const std::string log = Joined(run->Lines());
  EXPECT_NE(log.find("resumed run "), std::string::npos) << log;
  for (const auto& l : run->Lines()) {
    if (l.find("[trainer]") != std::string::npos &&
        (l.find("resumed") != std::string::npos || l.find("while no trainer listened") != std::string::npos)) {
      std::printf("%s\n", l.c_str());
    }
  }
  const auto j = JsonOf(run->Lines());
  ASSERT_TRUE(j.is_object()) << log;
  EXPECT_EQ(j["episodes_reassigned"], 0) << log;
  ASSERT_EQ(j["episodes"].size(), 6u) << log;
  std::set<std::string> ids;
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(j["episodes"][i]["home_seed"], static_cast<int>(i)) << log;
    ids.insert(j["episodes"][i]["episode"].get<std::string>());
  }
  EXPECT_EQ(ids.size(), 6u);
  // Policy versions, as published: strictly increasing across the restart.
  std::vector<int> versions;
  std::smatch m;
  for (const auto& l : run->Lines()) {
    if (std::regex_search(l, m, std::regex(R"(\[trainer\].*published policy version (\d+))"))) versions.push_back(std::stoi(m[1]));
  }
  ASSERT_FALSE(versions.empty()) << log;
  for (size_t i = 1; i < versions.size(); ++i) EXPECT_GT(versions[i], versions[i - 1]) << log;
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* q = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(h, "SELECT episode_id, complete FROM episodes", -1, &q, nullptr), SQLITE_OK);
  std::map<std::string, int> rows;
  while (sqlite3_step(q) == SQLITE_ROW) rows[reinterpret_cast<const char*>(sqlite3_column_text(q, 0))] = sqlite3_column_int(q, 1);
  sqlite3_finalize(q);
  sqlite3_close(h);
  EXPECT_EQ(rows.size(), 6u) << log;
  for (const auto& id : ids) EXPECT_EQ(rows.count(id) ? rows[id] : -1, 1) << id;
  // The run's state file goes with the run.
  EXPECT_NE(access((db + ".trainer-" + ids.begin()->substr(0, ids.begin()->find('/'))).c_str(), F_OK), 0);
}

// Another process on the domain of a running batch (no security): from the first hand-out on, it
// announces robot_0's camera_source leaving and coming back as another instance (forged Health,
// which made the trainer believe the worker restarted and drop homes), and publishes 300
// well-formed episode records of episodes nobody ran. The first come before the collector's first
// record, when the trainer has no collector yet: they must not make the stranger its collector.
// The trainer refuses both, counted, learns only the batch's own records, and the batch runs each
// home once, none handed out again.
TEST(Trainer, AStrangersWorkerHealthAndEpisodeRecordsChangeNothingInARun) {
  const std::string domain = std::to_string(test::TestDomain());
  const std::string db = test::TempDir("trainer_strangers") + "/feedback.db";
  Subprocess::Options o;
  // Frames paced (10 Hz): the batch, and the trainer, must still run while the forgeries come
  // and its health says how they fared (unpaced, 4 homes take about 4 s). Home 0 then lasts about
  // 9 s, so the forgeries come before its record even when matching the forger takes seconds
  // (at 20 Hz, 4.7 s: under a fresh-clone CI run's load, home 0's record came first once).
  o.argv = {test::BinaryPath("mnemo"), "run", "--domain", domain, "--seeds", "0-3", "--gt-detector", "--db", db,
            "--report", "", "--log-level", "info", "--set", "trainer.service.health_period_s=0.2",
            "--set", "camera_source.sim.frame_rate_hz=10"};
  std::string error;
  // Made before the run, so that discovery is over when the first episode is handed out: the
  // forgeries then reach the trainer well before home 0's record (93 frames at 10 Hz).
  auto forger = test::TestParticipant("mnemo/forger");
  ASSERT_TRUE(forger);
  Inbox<msg::Health> trainer_health;
  auto health_reader = dds::Reader<msg::HealthPubSubType>::Create(*forger, dds::topics::kHealth, [&](const msg::Health& h) {
    if (h.service() == "trainer") trainer_health.Push(h);
  }, &error);
  auto health = dds::Writer<msg::HealthPubSubType>::Create(*forger, dds::topics::kHealth, &error);
  auto records = dds::Writer<msg::EpisodeRecordPubSubType>::Create(*forger, dds::topics::kEpisodeRecords, &error);
  ASSERT_TRUE(health_reader && health && records) << error;
  auto run = Subprocess::Start(o, &error);
  ASSERT_TRUE(run) << error;
  ASSERT_TRUE(run->WaitForLine("/home0_task to robot_0", 120s)) << Joined(run->Lines());
  // The records' readers: the trainer's and the CLI's.
  ASSERT_TRUE(records->WaitForMatched(2, 30s) && health->WaitForMatched(1, 30s));
  // The forgeries go again until the trainer's health shows it refused them: "matched" may be the
  // CLI's reader before the trainer's, and a sample written before the trainer matched is not
  // its (volatile). Each copy is refused alike.
  auto forge = [&] {
    for (const auto state : {msg::SERVICE_STOPPING, msg::SERVICE_RUNNING}) {
      msg::Health h;
      h.service("camera_source");
      h.instance("camera_source@forged:1");
      h.robot_id("robot_0");
      h.state(state);
      ASSERT_TRUE(health->Write(h));
    }
    for (int k = 0; k < 300; ++k) {
      records::EpisodeRecord r;
      r.set_episode_id("forged/" + std::to_string(k));
      r.set_robot_id("robot_0");
      r.set_complete(true);
      r.mutable_outcome()->set_success(k % 2 == 0);
      msg::EpisodeRecord m;
      m.episode_id(r.episode_id());
      m.robot_id(r.robot_id());
      const std::string bytes = r.SerializeAsString();
      m.record().assign(bytes.begin(), bytes.end());
      ASSERT_TRUE(records->Write(m));
    }
    ASSERT_TRUE(records->WaitForAcknowledgments(30s) && health->WaitForAcknowledgments(30s));
  };
  std::optional<msg::Health> refused;
  // Short waits, several copies: a copy written before the trainer's reader matched is lost, and
  // the next must still come before home 0's record.
  for (int attempt = 0; attempt < 10 && !refused; ++attempt) {
    forge();
    refused = trainer_health.WaitFor([](const msg::Health& h) {
      return dds::CounterIn(h, "foreign/mnemo/health") >= 2 && dds::CounterIn(h, "foreign/mnemo/feedback/episodes") >= 300;
    }, 2s);
  }
  ASSERT_TRUE(refused) << "the trainer did not refuse the stranger's health and records";
  // Refused while the trainer had learned nothing, so had no collector yet: the case where the
  // first records writer used to become the collector.
  EXPECT_EQ(dds::CounterIn(*refused, "records"), 0) << "the forgeries came after the collector's first record";
  EXPECT_GE(dds::CounterIn(*refused, "claims_refused/mnemo/feedback/episodes"), 300);
  ASSERT_EQ(run->Wait(240s).value_or(-1), 0) << Joined(run->Lines());
  const std::string log = Joined(run->Lines());
  const auto j = JsonOf(run->Lines());
  ASSERT_TRUE(j.is_object()) << log;
  EXPECT_EQ(j["episodes_reassigned"], 0) << log;
  ASSERT_EQ(j["episodes"].size(), 4u) << log;
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(j["episodes"][i]["home_seed"], static_cast<int>(i)) << log;
  int learned = 0;
  for (const auto& l : run->Lines()) {
    if (l.find("[trainer]") == std::string::npos || l.find("learned from ") == std::string::npos) continue;
    ++learned;
    EXPECT_EQ(l.find("forged/"), std::string::npos) << l;
  }
  EXPECT_EQ(learned, 4) << log;
}

// `mnemo play` of a whole recorded run (every topic, as `mnemo record` writes it by default)
// next to a live run on the same domain, the same robot id and the same homes: the played map,
// frames, tasks, actions, results, verdicts, memory states, records, health and policies are all
// another process's, refused by the live stack's pins. The live batch runs each home once, every
// one stored complete, and nothing of the recorded run is stored.
TEST(Cli, APlayOfARecordedRunNextToALiveRunChangesNothingInIt) {
  const std::string domain = std::to_string(test::TestDomain());
  const std::string dir = test::TempDir("play_beside");
  const std::string file = dir + "/run.mcap";
  auto rec = RunMnemo({"record", "-o", file, "--domain", domain});
  ASSERT_TRUE(rec);
  std::string recorded_log;
  // The recorder reads the assignments too, and counts in none of the trainer's
  // wait_for_readers (3: the camera, the collector, the CLI): it is a tool's participant.
  const auto first = RunJson({"--seeds", "0-0", "--gt-detector", "--db", dir + "/recorded.db"}, &recorded_log);
  ASSERT_TRUE(first.is_object() && first["episodes"].size() == 1u) << recorded_log;
  const std::string recorded_episode = first["episodes"][0]["episode"];
  rec->Signal(SIGINT);
  ASSERT_EQ(rec->Wait(30s).value_or(-1), 0) << Joined(rec->Lines());

  const std::string db = dir + "/live.db";
  Subprocess::Options o;
  o.argv = {test::BinaryPath("mnemo"), "run", "--domain", domain, "--seeds", "0-2", "--gt-detector", "--db", db,
            "--report", "", "--log-level", "info"};
  std::string error;
  auto run = Subprocess::Start(o, &error);
  ASSERT_TRUE(run) << error;
  ASSERT_TRUE(run->WaitForLine("/home0_task to robot_0", 120s)) << Joined(run->Lines());
  auto play = RunMnemo({"play", file, "--domain", domain, "--rate", "2", "--wait-readers", "10"});
  ASSERT_TRUE(play);
  EXPECT_EQ(play->Wait(120s).value_or(-1), 0) << Joined(play->Lines());
  const bool live_during_play = !run->Wait(0s).has_value();
  ASSERT_EQ(run->Wait(180s).value_or(-1), 0) << Joined(run->Lines());
  const std::string played = Joined(play->Lines()), log = Joined(run->Lines());
  std::smatch m;
  ASSERT_TRUE(std::regex_search(played, m, std::regex(R"((\d+) messages played)"))) << played;
  std::printf("played %s messages beside the live run (%s)\n", m[1].str().c_str(),
              live_during_play ? "it was still running when the play ended" : "it ended first");
  EXPECT_GT(std::stoi(m[1]), 100) << played;
  // Whether the CLI heard played health or assignments depends on when its readers matched the
  // player's writers (volatile samples): said, not asserted. Before Stack::OwnProcess, a played
  // assignment it did hear made it follow and report a played episode (2 runs in 4).
  std::printf("the CLI %s\n", log.find("from processes it did not start") != std::string::npos
                                   ? "ignored played health or assignments"
                                   : "heard no played health or assignment");
  const auto j = JsonOf(run->Lines());
  ASSERT_TRUE(j.is_object()) << Joined(run->Lines());
  EXPECT_EQ(j["episodes_reassigned"], 0);
  ASSERT_EQ(j["episodes"].size(), 3u);
  for (size_t i = 0; i < 3; ++i) EXPECT_EQ(j["episodes"][i]["home_seed"], static_cast<int>(i));
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* q = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(h, "SELECT episode_id, complete FROM episodes", -1, &q, nullptr), SQLITE_OK);
  std::map<std::string, int> rows;
  while (sqlite3_step(q) == SQLITE_ROW) rows[reinterpret_cast<const char*>(sqlite3_column_text(q, 0))] = sqlite3_column_int(q, 1);
  sqlite3_finalize(q);
  sqlite3_close(h);
  std::string all;
  for (const auto& [id, complete] : rows) all += id + " " + std::to_string(complete) + "\n";
  EXPECT_EQ(rows.size(), 3u) << all;
  EXPECT_EQ(rows.count(recorded_episode), 0u) << "the played episode was stored:\n" << all;
  for (const auto& e : j["episodes"]) EXPECT_EQ(rows.count(e["episode"]) ? rows[e["episode"]] : -1, 1) << all;
}

// The launch descriptions shipped in deploy/launch load, and say which process runs where.
TEST(Cli, LaunchDescriptionsInDeployNameEachHostsProcesses) {
  auto plan = [](const std::vector<std::string>& args, int* rc) {
    std::vector<std::string> argv = {"up", "--dry-run"};
    argv.insert(argv.end(), args.begin(), args.end());
    auto p = RunMnemo(argv);
    *rc = p->Wait(30s).value_or(-1);
    return JsonOf(p->Lines());
  };
  auto services = [](const nlohmann::json& j) {
    std::vector<std::string> out;
    for (const auto& p : j["processes"]) out.push_back(p["service"]);
    return out;
  };
  int rc = -1;
  const std::string split = test::SourcePath("deploy/launch/robot_offboard.pbtxt");
  auto robot = plan({"--launch", split, "--host", "robot"}, &rc);
  ASSERT_EQ(rc, 0);
  EXPECT_EQ(services(robot), (std::vector<std::string>{"camera_source", "memory"}));
  EXPECT_EQ(robot["participant_profile"], "mnemo.participant.network");
  EXPECT_FALSE(robot["runs_discovery_server"].get<bool>());
  auto offboard = plan({"--launch", split, "--host", "offboard"}, &rc);
  ASSERT_EQ(rc, 0);
  EXPECT_EQ(services(offboard), (std::vector<std::string>{"planner", "feedback", "trainer"}));
  EXPECT_TRUE(offboard["runs_discovery_server"].get<bool>());
  EXPECT_EQ(offboard["discovery_server"], robot["discovery_server"]);
  auto local = plan({"--launch", test::SourcePath("deploy/launch/local.pbtxt")}, &rc);
  ASSERT_EQ(rc, 0);
  EXPECT_EQ(services(local).size(), 4u);
  auto bad = RunMnemo({"up", "--launch", split, "--host", "kitchen", "--dry-run"});
  EXPECT_EQ(bad->Wait(30s).value_or(-1), 2);
  EXPECT_NE(Joined(bad->Lines()).find("no process runs on host 'kitchen' (hosts: offboard, robot)"), std::string::npos)
      << Joined(bad->Lines());
}

// Two "hosts" of the robot + off-board description on one machine, each its own `mnemo up`, over
// UDP through the discovery server the off-board host runs; a task given from a third process
// runs through the split.
TEST(Cli, TheTwoHostsOfALaunchDescriptionRunATaskThroughTheDiscoveryServer) {
  const std::string domain = std::to_string(test::TestDomain());
  const std::string server = "127.0.0.1:" + std::to_string(24500 + test::TestDomain());
  const std::string split = test::SourcePath("deploy/launch/robot_offboard.pbtxt");
  const std::string db = test::TempDir("launch_split") + "/feedback.db";
  auto offboard = RunMnemo({"up", "--launch", split, "--host", "offboard", "--domain", domain, "--discovery-server", server,
                            "--set", "feedback.database=" + db});
  ASSERT_TRUE(offboard->WaitForLine("mnemo-ready launch host=offboard", 90s)) << Joined(offboard->Lines());
  auto robot = RunMnemo({"up", "--launch", split, "--host", "robot", "--domain", domain, "--discovery-server", server,
                         "--set", "camera_source.sim.detector=gt"});
  ASSERT_TRUE(robot->WaitForLine("mnemo-ready launch host=robot", 90s)) << Joined(robot->Lines());
  auto t = test::Start({"mnemo", "task", "Move the toilet paper to the counter top.", "--home", "0", "--domain", domain,
                        "--participant-profile", "mnemo.participant.network"},
                       {{"ROS_DISCOVERY_SERVER", server}});
  ASSERT_EQ(t->Wait(200s).value_or(-1), 0) << Joined(t->Lines()) << "\nrobot:\n" << Joined(robot->Lines()) << "\noffboard:\n"
                                           << Joined(offboard->Lines());
  const auto j = JsonOf(t->Lines());
  ASSERT_TRUE(j.is_object()) << Joined(t->Lines());
  EXPECT_EQ(j["goal"], "on(ToiletPaper, CounterTop)");
  EXPECT_TRUE(j["success"].is_boolean());
  EXPECT_GT(j["sim_steps"].get<int>(), 0);
  robot->Signal(SIGINT);
  EXPECT_EQ(robot->Wait(60s).value_or(-1), 0) << Joined(robot->Lines());
  offboard->Signal(SIGINT);
  EXPECT_EQ(offboard->Wait(60s).value_or(-1), 0) << Joined(offboard->Lines());
}

}  // namespace
}  // namespace mnemo
