// An installed mnemo, as a robot gets it: `cmake --install` to a prefix runs its main job from any
// directory with the source and build trees hidden, `mnemo up` starts the stack from the
// installed launch description, and the Debian package builds, lists the install layout,
// passes lintian, and installs and removes cleanly.
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.h"

namespace mnemo {
namespace {

using namespace std::chrono_literals;

using test::Joined;

struct Result {
  int rc = -1;
  std::string output;
};

Result RunCommand(const std::vector<std::string>& argv, std::chrono::seconds timeout,
           std::vector<std::pair<std::string, std::string>> env = {}) {
  Subprocess::Options o;
  o.argv = argv;
  if (o.argv[0][0] != '/') o.argv.insert(o.argv.begin(), "/usr/bin/env");  // Subprocess execs a path, not a name
  o.env = std::move(env);
  std::string error;
  auto p = Subprocess::Start(o, &error);
  if (!p) return {-1, error};
  const int rc = p->Wait(timeout).value_or(-1);
  return {rc, Joined(p->Lines())};
}

Result Shell(const std::string& script, std::chrono::seconds timeout) { return RunCommand({"/bin/sh", "-c", script}, timeout); }

bool Exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

// A fresh directory outside the source and build trees (the test hides both from the installed
// binaries, so the prefix cannot live in the build's temp folder).
std::string OutsideDir(const std::string& name) {
  std::string templ = std::string(std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp") + "/mnemo-" + name + "-XXXXXX";
  if (!::mkdtemp(templ.data())) return "";
  return templ;
}

// Removes the directories it holds when the test passed (a failed one keeps them to look at).
struct RemovedOnSuccess {
  std::vector<std::string> dirs;
  ~RemovedOnSuccess() {
    if (::testing::Test::HasFailure()) return;
    for (const auto& d : dirs) {
      if (!d.empty()) std::system(("rm -rf '" + d + "'").c_str());
    }
  }
};

std::string BuildDir() { return MNEMO_TEST_BUILD_DIR; }
std::string SourceDir() { return MNEMO_TEST_SOURCE_DIR; }

// `script` run in a mount namespace where the source tree and the build tree are empty
// directories (tmpfs mounted over them): nothing it starts can read either. As root, unshare
// needs nothing else; otherwise a user namespace maps us to root inside.
std::string Hidden(const std::string& script) {
  std::string mounts = "mount -t tmpfs mnemo-hidden '" + SourceDir() + "'";
  if (BuildDir().rfind(SourceDir() + "/", 0) != 0) mounts += " && mount -t tmpfs mnemo-hidden '" + BuildDir() + "'";
  const std::string unshare = ::geteuid() == 0 ? "unshare --mount --propagation private" : "unshare --mount --map-root-user";
  return "exec " + unshare + " /bin/sh -c \"" + mounts + " && test ! -e '" + SourceDir() + "/CMakeLists.txt' && " + script + "\"";
}

// One install, checked the ways a robot uses it (one test, so the prefix is installed once):
// - the install layout of core/paths.h, and no installed file names the source or the build
//   tree (a compiled-in path would tie the binaries to a tree the robot does not have);
// - `--version` of the CLI and of a service names the version and the commit, and so does the
//   health a service started from the prefix publishes;
// - the main job from the prefix, in another working directory, with both trees hidden: two
//   episodes complete and the report is written;
// - `mnemo up` with the installed one-host launch description starts every service (hidden
//   trees again), and the stack takes a task.
TEST(Install, APrefixRunsTheMainJobAndTheStackWithNoSourceOrBuildTree) {
  RemovedOnSuccess cleanup;
  const std::string prefix = OutsideDir("prefix");
  cleanup.dirs.push_back(prefix);
  ASSERT_FALSE(prefix.empty());
  const auto installed = RunCommand({"cmake", "--install", BuildDir(), "--prefix", prefix, "--strip"}, 300s);
  ASSERT_EQ(installed.rc, 0) << installed.output;

  for (const char* f : {"bin/mnemo", "bin/mnemo-make-keystore", "lib/mnemo/camera_source", "lib/mnemo/memory",
                        "lib/mnemo/planner", "lib/mnemo/feedback", "lib/mnemo/trainer", "lib/mnemo/detector",
                        "share/mnemo/fastdds/mnemo_profiles.xml", "share/mnemo/config/memory.pbtxt",
                        "share/mnemo/detector/detector.js", "share/mnemo/detector/package-lock.json",
                        "share/mnemo/launch/local.pbtxt", "share/mnemo/launch/robot_offboard.pbtxt",
                        "share/mnemo/data/procthor/receptacles.json", "share/mnemo/data/procthor/LICENSE",
                        "share/doc/mnemo/copyright", "lib/systemd/system/mnemo@.service"}) {
    EXPECT_TRUE(Exists(prefix + "/" + f)) << f;
  }
  for (const std::string& tree : {SourceDir(), BuildDir()}) {
    const auto r = Shell("grep -rlF '" + tree + "' '" + prefix + "'", 60s);
    EXPECT_EQ(r.rc, 1) << "installed files name " << tree << ":\n" << r.output;
  }

  const auto cli = RunCommand({prefix + "/bin/mnemo", "--version"}, 10s);
  ASSERT_EQ(cli.rc, 0) << cli.output;
  const std::regex version(R"(^mnemo (\d+\.\d+\.\d+) \(commit ([0-9a-f]{12}(\+dirty)?|unknown)\)\n$)");
  std::smatch m;
  ASSERT_TRUE(std::regex_match(cli.output, m, version)) << cli.output;
  EXPECT_EQ(m[1].str(), MNEMO_TEST_VERSION);
  const std::string expected = m[1].str() + " (commit " + m[2].str() + ")";
  const auto service = RunCommand({prefix + "/lib/mnemo/memory", "--version"}, 10s);
  EXPECT_EQ(service.rc, 0);
  EXPECT_EQ(service.output, "memory " + expected + "\n");

  const std::string domain = std::to_string(test::TestDomain());
  {
    Subprocess::Options o;
    o.argv = {prefix + "/lib/mnemo/memory", "--domain", domain};
    std::string error;
    auto memory = Subprocess::Start(o, &error);
    ASSERT_TRUE(memory) << error;
    ASSERT_TRUE(memory->WaitForLine("mnemo-ready", 30s)) << Joined(memory->Lines());
    const auto health = RunCommand({prefix + "/bin/mnemo", "health", "--domain", domain, "--count", "1", "--seconds", "20"}, 40s);
    EXPECT_NE(health.output.find("\"version\":\"" + expected + "\""), std::string::npos) << health.output;
    memory->Stop();
  }

  const std::string work = OutsideDir("work");
  cleanup.dirs.push_back(work);
  ASSERT_FALSE(work.empty());
  const auto run = Shell(Hidden("cd '" + work + "' && exec '" + prefix + "/bin/mnemo' run --seeds 0-1 --gt-detector --domain " + domain), 600s);
  ASSERT_EQ(run.rc, 0) << run.output;
  // The summary is the indented JSON object between a line "{" and a line "}".
  const size_t open = run.output.find("\n{\n"), close = run.output.find("\n}\n", open);
  ASSERT_TRUE(open != std::string::npos && close != std::string::npos) << run.output;
  const auto summary = nlohmann::json::parse(run.output.substr(open + 1, close - open + 2), nullptr, false);
  ASSERT_TRUE(summary.is_object()) << run.output;
  EXPECT_EQ(summary["episodes"].size(), 2u) << run.output;
  EXPECT_TRUE(Exists(work + "/mnemo-report/index.html"));
  EXPECT_TRUE(Exists(work + "/mnemo-report/report.json"));
  EXPECT_TRUE(Exists(work + "/mnemo-feedback.db"));

  Subprocess::Options o;
  o.argv = {"/bin/sh", "-c", Hidden("cd '" + work + "' && exec '" + prefix + "/bin/mnemo' up --launch '" + prefix +
                                    "/share/mnemo/launch/local.pbtxt' --domain " + domain)};
  std::string error;
  auto up = Subprocess::Start(o, &error);
  ASSERT_TRUE(up) << error;
  ASSERT_TRUE(up->WaitForLine("mnemo-ready launch", 90s)) << Joined(up->Lines());
  const auto task = RunCommand({prefix + "/bin/mnemo", "task", "Move the toilet paper to the counter top.", "--home", "0",
                         "--domain", domain, "--timeout", "120"},
                        200s);
  EXPECT_EQ(task.rc, 0) << task.output << "\nmnemo up:\n" << Joined(up->Lines());
  EXPECT_NE(task.output.find("\"success\""), std::string::npos) << task.output;
  up->Signal(SIGINT);
  EXPECT_EQ(up->Wait(60s).value_or(-1), 0) << Joined(up->Lines());
}

// The Debian package: built by CPack from this build, it lists the install layout under /usr,
// depends on the runtime libraries it links (dpkg-shlibdeps) and on fastdds-tools, and lintian
// reports no error. As root on a machine without mnemo installed, it installs with dpkg -i, runs,
// and removes with dpkg -r leaving none of its files.
TEST(Package, TheDebBuildsListsItsFilesPassesLintianAndInstallsAndRemovesCleanly) {
  RemovedOnSuccess cleanup;
  const std::string out = OutsideDir("deb");
  cleanup.dirs.push_back(out);
  ASSERT_FALSE(out.empty());
  const auto built = RunCommand({"cpack", "--config", BuildDir() + "/CPackConfig.cmake", "-B", out}, 600s);
  ASSERT_EQ(built.rc, 0) << built.output;
  const auto found = Shell("ls '" + out + "'/mnemo_*_amd64.deb", 10s);
  ASSERT_EQ(found.rc, 0) << found.output;
  const std::string deb = found.output.substr(0, found.output.find('\n'));

  const auto contents = RunCommand({"dpkg-deb", "-c", deb}, 30s);
  ASSERT_EQ(contents.rc, 0) << contents.output;
  for (const char* f : {"./usr/bin/mnemo", "./usr/lib/mnemo/camera_source", "./usr/lib/mnemo/memory",
                        "./usr/lib/mnemo/planner", "./usr/lib/mnemo/feedback", "./usr/lib/mnemo/trainer",
                        "./usr/lib/mnemo/detector", "./usr/share/mnemo/detector/detector.js",
                        "./usr/share/mnemo/fastdds/mnemo_profiles.xml", "./usr/share/mnemo/config/camera_source.pbtxt",
                        "./usr/share/mnemo/launch/robot_offboard.pbtxt", "./usr/share/mnemo/data/procthor/assets.json",
                        "./usr/share/doc/mnemo/copyright"}) {
    EXPECT_NE(contents.output.find(std::string(f) + "\n"), std::string::npos) << f << " not in\n" << contents.output;
  }
  const auto depends = RunCommand({"dpkg-deb", "-f", deb, "Depends"}, 30s);
  for (const char* d : {"libfastrtps", "libopencv-core", "libprotobuf", "libspdlog", "libsqlite3", "fastdds-tools"}) {
    EXPECT_NE(depends.output.find(d), std::string::npos) << d << " not in Depends: " << depends.output;
  }
  // The detector's npm packages (and the model in them) are not redistributed.
  EXPECT_EQ(contents.output.find("node_modules"), std::string::npos) << contents.output;
  const auto lint = RunCommand({"lintian", "--no-tag-display-limit", deb}, 300s);
  EXPECT_EQ(lint.output.find("E: "), std::string::npos) << lint.output;

  if (::geteuid() != 0) GTEST_SKIP() << "dpkg -i needs root; the package was built, listed and linted";
  if (Shell("dpkg-query -W -f='${Status}' mnemo 2>/dev/null | grep -q 'install ok installed'", 10s).rc == 0) {
    GTEST_SKIP() << "a mnemo package is installed on this machine already; not replacing it";
  }
  const auto installed = RunCommand({"dpkg", "-i", deb}, 300s);
  ASSERT_EQ(installed.rc, 0) << installed.output;
  const auto version = RunCommand({"/usr/bin/mnemo", "--version"}, 10s);
  EXPECT_EQ(version.rc, 0) << version.output;
  const auto service = RunCommand({"/usr/lib/mnemo/planner", "--version"}, 10s);
  EXPECT_EQ(service.output, "planner" + version.output.substr(5)) << "the package's CLI and services are one build";
  const auto removed = RunCommand({"dpkg", "-r", "mnemo"}, 300s);
  EXPECT_EQ(removed.rc, 0) << removed.output;
  EXPECT_FALSE(Exists("/usr/bin/mnemo"));
  EXPECT_FALSE(Exists("/usr/lib/mnemo"));
  EXPECT_FALSE(Exists("/usr/share/mnemo"));
}

}  // namespace
}  // namespace mnemo
