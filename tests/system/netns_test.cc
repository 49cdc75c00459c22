// The robot + off-board split on two network namespaces joined by a veth pair, each with its own
// /dev/shm and hostname, as two hosts would be: camera_source and memory in "robot", planner,
// feedback, trainer and the discovery server in "offboard" (deploy/launch/robot_offboard.pbtxt).
// Tasks given off-board complete; the bytes that cross the link per episode are measured with
// and without off-board monitors; an off-board raw-frame reader gets nothing unless it names the
// robot's frames partition. Needs CAP_NET_ADMIN and CAP_SYS_ADMIN (unshare, ip netns): skipped
// with the reason where the machine forbids them.
#include <gtest/gtest.h>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "test_support.h"

namespace mnemo {
namespace {

using namespace std::chrono_literals;

int Sh(const std::string& cmd) { return std::system((cmd + " >/dev/null 2>&1").c_str()); }

std::string Joined(const Subprocess& p) {
  std::string out;
  for (const auto& l : p.Lines()) out += l + "\n";
  return out;
}

/// Two namespaces and their link, and a /dev/shm per "host" (a tmpfs every process of that host
/// mounts as its /dev/shm: processes of one host share it, as on a real machine, and the two hosts
/// do not); removed on destruction (after the processes in them stopped).
struct Link {
  std::string robot_ns, offboard_ns, robot_if, offboard_if, robot_ip, offboard_ip;
  std::string robot_shm, offboard_shm;
  bool ok = false;
  explicit Link(int d) {
    const std::string id = std::to_string(d);
    robot_ns = "mnemo_r" + id;
    offboard_ns = "mnemo_o" + id;
    robot_if = "mvr" + id;
    offboard_if = "mvo" + id;
    robot_ip = "10.201." + id + ".1";
    offboard_ip = "10.201." + id + ".2";
    robot_shm = "/tmp/mnemo_shm_r" + id;
    offboard_shm = "/tmp/mnemo_shm_o" + id;
    Remove();  // a previous run's, if it crashed
    ok = Sh("mkdir -p " + robot_shm + " " + offboard_shm) == 0 && Sh("mount -t tmpfs -o size=512m tmpfs " + robot_shm) == 0 &&
         Sh("mount -t tmpfs -o size=512m tmpfs " + offboard_shm) == 0 && Sh("ip netns add " + robot_ns) == 0 && Sh("ip netns add " + offboard_ns) == 0 &&
         Sh("ip link add " + robot_if + " type veth peer name " + offboard_if) == 0 &&
         Sh("ip link set " + robot_if + " netns " + robot_ns) == 0 && Sh("ip link set " + offboard_if + " netns " + offboard_ns) == 0 &&
         Sh("ip -n " + robot_ns + " addr add " + robot_ip + "/24 dev " + robot_if) == 0 &&
         Sh("ip -n " + offboard_ns + " addr add " + offboard_ip + "/24 dev " + offboard_if) == 0 &&
         Sh("ip -n " + robot_ns + " link set " + robot_if + " up") == 0 && Sh("ip -n " + offboard_ns + " link set " + offboard_if + " up") == 0 &&
         Sh("ip -n " + robot_ns + " link set lo up") == 0 && Sh("ip -n " + offboard_ns + " link set lo up") == 0;
  }
  void Remove() {
    Sh("ip netns del " + robot_ns);
    Sh("ip netns del " + offboard_ns);
    for (const auto& d : {robot_shm, offboard_shm}) {
      Sh("umount " + d);
      Sh("rmdir " + d);
    }
  }
  ~Link() { Remove(); }
  /// Bytes through the off-board end of the link so far (received + sent), from its /proc/net/dev.
  int64_t Bytes() const {
    FILE* f = popen(("ip netns exec " + offboard_ns + " cat /proc/net/dev").c_str(), "r");
    if (!f) return -1;
    char line[512];
    int64_t total = -1;
    while (fgets(line, sizeof line, f)) {
      std::string l(line);
      const size_t colon = l.find(':');
      if (colon == std::string::npos || l.substr(0, colon).find(offboard_if) == std::string::npos) continue;
      std::istringstream in(l.substr(colon + 1));
      int64_t rx = 0, tx = 0, skip = 0;
      in >> rx;
      for (int k = 0; k < 7; ++k) in >> skip;
      in >> tx;
      total = rx + tx;
    }
    pclose(f);
    return total;
  }
};

/// `argv` (argv[0] a mnemo binary name) on a "host": network namespace `ns`, `shm` as /dev/shm,
/// hostname `host`.
std::unique_ptr<Subprocess> InNamespace(const std::string& ns, const std::string& shm, const std::string& host,
                                        std::vector<std::string> argv, std::vector<std::pair<std::string, std::string>> env = {}) {
  Subprocess::Options o;
  o.argv = {"/usr/sbin/ip", "netns", "exec", ns, "unshare", "-m", "-u", "--", "/bin/sh", "-c",
            "mount --bind " + shm + " /dev/shm && hostname " + host + " && exec \"$0\" \"$@\""};
  argv[0] = test::BinaryPath(argv[0]);
  o.argv.insert(o.argv.end(), argv.begin(), argv.end());
  o.env = std::move(env);
  std::string error;
  auto p = Subprocess::Start(o, &error);
  if (!p) ADD_FAILURE() << error;
  return p;
}

nlohmann::json LastJson(const Subprocess& p) {
  nlohmann::json out;
  std::string block;
  bool in = false;
  for (const auto& l : p.Lines()) {
    if (l == "{") in = true;
    if (in) block += l + "\n";
    if (l == "}") {
      in = false;
      out = nlohmann::json::parse(block, nullptr, false);
      block.clear();
    }
    if (!in && l.rfind("{\"", 0) == 0) {
      auto j = nlohmann::json::parse(l, nullptr, false);
      if (!j.is_discarded()) out = j;
    }
  }
  return out;
}

/// Empty where this machine lets the test make network and mount namespaces; else why not.
std::string NamespacesForbidden() {
  if (Sh("unshare -n -m true") == 0 && Sh("ip netns list") == 0) return "";
  return "this machine forbids network or mount namespaces (unshare -n -m, ip netns): the split test needs "
         "CAP_NET_ADMIN and CAP_SYS_ADMIN";
}

/// Stops a `mnemo hz --json` process; the samples its summary line counted (-1: no summary).
int64_t HzSamples(Subprocess& m) {
  m.Signal(SIGINT);
  m.Wait(30s);
  for (const auto& l : m.Lines()) {
    const auto j = nlohmann::json::parse(l, nullptr, false);
    if (j.is_object() && j.value("summary", false)) return j["samples"].get<int64_t>();
  }
  return -1;
}

TEST(Split, RobotAndOffboardNamespacesRunTasksAndKeepRawFramesOnTheRobot) {
  if (const std::string why = NamespacesForbidden(); !why.empty()) GTEST_SKIP() << why;
  const int d = test::TestDomain();
  Link link(d);
  ASSERT_TRUE(link.ok) << "could not make the namespaces and their veth pair";
  const std::string domain = std::to_string(d);
  const std::string server = link.offboard_ip + ":11811";
  const std::vector<std::pair<std::string, std::string>> client = {{"ROS_DISCOVERY_SERVER", server}};
  const std::string split = test::SourcePath("deploy/launch/robot_offboard.pbtxt");
  const std::string dir = test::TempDir("netns_split");
  auto offboard = InNamespace(link.offboard_ns, link.offboard_shm, "offboard",
                              {"mnemo", "up", "--launch", split, "--host", "offboard", "--domain", domain, "--discovery-server", server,
                               "--set", "feedback.database=" + dir + "/feedback.db"});
  ASSERT_TRUE(offboard && offboard->WaitForLine("mnemo-ready launch host=offboard", 90s)) << Joined(*offboard);
  auto robot = InNamespace(link.robot_ns, link.robot_shm, "robot",
                           {"mnemo", "up", "--launch", split, "--host", "robot", "--domain", domain, "--discovery-server", server,
                            "--set", "camera_source.sim.detector=gt"});
  ASSERT_TRUE(robot && robot->WaitForLine("mnemo-ready launch host=robot", 90s)) << Joined(*robot);

  auto task = [&](const std::string& home, int64_t* bytes) {
    const int64_t before = link.Bytes();
    auto t = InNamespace(link.offboard_ns, link.offboard_shm, "offboard",
                         {"mnemo", "task", "Move the toilet paper to the counter top.", "--home", home, "--domain", domain,
                          "--participant-profile", "mnemo.participant.network", "--timeout", "120"},
                         client);
    const int rc = t->Wait(200s).value_or(-1);
    *bytes = link.Bytes() - before;
    EXPECT_EQ(rc, 0) << Joined(*t) << "\nrobot:\n" << Joined(*robot) << "\noffboard:\n" << Joined(*offboard);
    return LastJson(*t);
  };
  auto monitor = [&](const std::string& topic, std::vector<std::string> extra = {}) {
    std::vector<std::string> argv = {"mnemo", "hz", topic, "--json", "--period", "1", "--domain", domain, "--participant-profile",
                                     "mnemo.participant.network"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return InNamespace(link.offboard_ns, link.offboard_shm, "offboard", argv, client);
  };

  // 1. No monitor.
  int64_t plain = 0;
  const auto first = task("0", &plain);
  ASSERT_TRUE(first.is_object());
  EXPECT_TRUE(first["success"].is_boolean());
  EXPECT_GT(first["sim_steps"].get<int>(), 0);
  // 2. Off-board monitors: compressed frames (what crosses) and raw frames in the default
  // partition (which must get nothing).
  auto compressed = monitor("mnemo/camera/frames_compressed");
  auto raw = monitor("mnemo/camera/frames");
  // Each episode starts once its monitor matched the camera's writer (discovery through the
  // server may take seconds under load): a late match would pull a part of the episode only.
  ASSERT_TRUE(compressed->WaitForLine("\"writers\":1", 90s)) << Joined(*compressed);
  int64_t monitored = 0;
  const auto second = task("0", &monitored);
  EXPECT_TRUE(second["success"].is_boolean());
  const int64_t compressed_samples = HzSamples(*compressed), raw_samples = HzSamples(*raw);
  EXPECT_GT(compressed_samples, 0) << Joined(*compressed);
  EXPECT_EQ(raw_samples, 0) << "raw frames crossed to an off-board reader by default:\n" << Joined(*raw);
  // 3. A reader that names the robot's frames partition on purpose does get them.
  auto named = monitor("mnemo/camera/frames", {"--frames-partition", "mnemo.host.robot"});
  ASSERT_TRUE(named->WaitForLine("\"writers\":1", 90s)) << Joined(*named);
  int64_t pulled = 0;
  task("0", &pulled);
  const int64_t named_samples = HzSamples(*named);
  EXPECT_GT(named_samples, 0) << Joined(*named);

  // 4. A network outage mid-episode: the link goes down for 3 s once the first step ran, then
  // comes back; the episode still completes (3 s is inside the participants' lease, so nobody is
  // dropped; reliable samples are resent).
  {
    const int64_t before = link.Bytes();
    auto t = InNamespace(link.offboard_ns, link.offboard_shm, "offboard",
                         {"mnemo", "task", "Move the toilet paper to the counter top.", "--home", "0", "--domain", domain,
                          "--participant-profile", "mnemo.participant.network", "--timeout", "120"},
                         client);
    ASSERT_TRUE(t->WaitForLine("step 0", 60s)) << Joined(*t);
    ASSERT_EQ(Sh("ip -n " + link.offboard_ns + " link set " + link.offboard_if + " down"), 0);
    std::this_thread::sleep_for(3s);  // the outage itself, not a wait for anything
    ASSERT_EQ(Sh("ip -n " + link.offboard_ns + " link set " + link.offboard_if + " up"), 0);
    EXPECT_EQ(t->Wait(200s).value_or(-1), 0) << "the split did not recover from the outage:\n" << Joined(*t);
    const auto j = LastJson(*t);
    EXPECT_TRUE(j.is_object() && j["success"].is_boolean()) << Joined(*t);
    EXPECT_GT(link.Bytes() - before, 0);
  }

  std::printf("{\"split_bytes_per_episode\": {\"no_monitor\": %lld, \"compressed_and_raw_monitors\": %lld, "
              "\"raw_frames_pulled_on_purpose\": %lld}, \"offboard_samples\": {\"compressed\": %lld, \"raw_default\": %lld, "
              "\"raw_named_partition\": %lld}}\n",
              static_cast<long long>(plain), static_cast<long long>(monitored), static_cast<long long>(pulled),
              static_cast<long long>(compressed_samples), static_cast<long long>(raw_samples),
              static_cast<long long>(named_samples));
  EXPECT_GT(plain, 0);
  EXPECT_GT(pulled, monitored) << "pulling raw frames should cost more than compressed ones";
  robot->Signal(SIGINT);
  EXPECT_EQ(robot->Wait(60s).value_or(-1), 0) << Joined(*robot);
  offboard->Signal(SIGINT);
  EXPECT_EQ(offboard->Wait(60s).value_or(-1), 0) << Joined(*offboard);
}

// The same split with DDS-Security (deploy/launch/robot_offboard_secure.pbtxt): discovery by
// unicast initial peers, since Fast DDS 2.9's discovery server has no security. A task given
// off-board completes; off-board, a monitor with the keystore's monitor identity gets the
// compressed frames while a reader without credentials, on the same peers, gets nothing.
TEST(Split, TheSecuredSplitRunsATaskOverInitialPeersAndAnOffboardStrangerGetsNothing) {
  if (const std::string why = NamespacesForbidden(); !why.empty()) GTEST_SKIP() << why;
  const int d = test::TestDomain();
  Link link(d);
  ASSERT_TRUE(link.ok) << "could not make the namespaces and their veth pair";
  const std::string keystore = test::MakeKeystore("split_keystore");
  const std::string domain = std::to_string(d);
  const std::string peers = link.robot_ip + "," + link.offboard_ip;
  const std::vector<std::pair<std::string, std::string>> client = {{"MNEMO_INITIAL_PEERS", peers}};
  const std::string split = test::SourcePath("deploy/launch/robot_offboard_secure.pbtxt");
  const std::string dir = test::TempDir("netns_secure_split");
  auto offboard = InNamespace(link.offboard_ns, link.offboard_shm, "offboard",
                              {"mnemo", "--security", keystore, "up", "--launch", split, "--host", "offboard", "--domain", domain,
                               "--initial-peers", peers, "--set", "feedback.database=" + dir + "/feedback.db"});
  ASSERT_TRUE(offboard && offboard->WaitForLine("mnemo-ready launch host=offboard", 90s)) << Joined(*offboard);
  auto robot = InNamespace(link.robot_ns, link.robot_shm, "robot",
                           {"mnemo", "--security", keystore, "up", "--launch", split, "--host", "robot", "--domain", domain,
                            "--initial-peers", peers, "--set", "camera_source.sim.detector=gt"});
  ASSERT_TRUE(robot && robot->WaitForLine("mnemo-ready launch host=robot", 90s)) << Joined(*robot);

  auto hz = [&](bool secured) {
    std::vector<std::string> argv = {"mnemo", "hz", "mnemo/camera/frames_compressed", "--json", "--period", "1", "--domain",
                                     domain, "--participant-profile", "mnemo.participant.peers"};
    if (secured) argv.insert(argv.begin() + 1, {"--security", keystore});
    return InNamespace(link.offboard_ns, link.offboard_shm, "offboard", argv, client);
  };
  auto monitor = hz(true);
  auto stranger = hz(false);
  // The episode is short: start it once the monitor's secured reader matched the camera's writer
  // (its handshake may take seconds under load), so "no samples" means refused, not late.
  ASSERT_TRUE(monitor->WaitForLine("\"writers\":1", 90s)) << Joined(*monitor);
  const int64_t before = link.Bytes();
  auto t = InNamespace(link.offboard_ns, link.offboard_shm, "offboard",
                       {"mnemo", "--security", keystore, "task", "Move the toilet paper to the counter top.", "--home", "0",
                        "--domain", domain, "--participant-profile", "mnemo.participant.peers", "--timeout", "120"},
                       client);
  const int rc = t->Wait(200s).value_or(-1);
  const int64_t bytes = link.Bytes() - before;
  ASSERT_EQ(rc, 0) << Joined(*t) << "\nrobot:\n" << Joined(*robot) << "\noffboard:\n" << Joined(*offboard);
  const auto verdict = LastJson(*t);
  ASSERT_TRUE(verdict.is_object()) << Joined(*t);
  EXPECT_TRUE(verdict["success"].is_boolean());
  EXPECT_GT(verdict["sim_steps"].get<int>(), 0);
  const int64_t monitor_samples = HzSamples(*monitor), stranger_samples = HzSamples(*stranger);
  EXPECT_GT(monitor_samples, 0) << Joined(*monitor);
  EXPECT_EQ(stranger_samples, 0) << "a reader without credentials got compressed frames:\n" << Joined(*stranger);
  std::printf("{\"secured_split\": {\"bytes_per_episode_with_monitor\": %lld, \"monitor_samples\": %lld, "
              "\"stranger_samples\": %lld}}\n",
              static_cast<long long>(bytes), static_cast<long long>(monitor_samples), static_cast<long long>(stranger_samples));
  robot->Signal(SIGINT);
  EXPECT_EQ(robot->Wait(60s).value_or(-1), 0) << Joined(*robot);
  offboard->Signal(SIGINT);
  EXPECT_EQ(offboard->Wait(60s).value_or(-1), 0) << Joined(*offboard);
}

}  // namespace
}  // namespace mnemo
