#include "test_support.h"

#include <fstream>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <mutex>

#include <gtest/gtest.h>

#include "core/domain_lease.h"

namespace mnemo::test {

int TestDomain() {
  static std::once_flag once;
  static std::unique_ptr<DomainLease> lease;
  std::call_once(once, [] {
    std::string error;
    lease = DomainLease::Acquire(&error);
    if (!lease) {
      std::fprintf(stderr, "TestDomain: %s\n", error.c_str());
      std::abort();
    }
  });
  return lease->domain_id();
}

std::string BinaryPath(const std::string& name) {
  if (name == "mnemo") return MNEMO_TEST_BIN_MNEMO;
  const std::string service = std::string(MNEMO_TEST_BUILD_DIR) + "/services/" + name + "/" + name;
  struct stat st;
  if (stat(service.c_str(), &st) == 0) return service;
  return std::string(MNEMO_TEST_BUILD_DIR) + "/tests/" + name;  // the suite's own helper programs
}

std::unique_ptr<Subprocess> Start(std::vector<std::string> argv, std::vector<std::pair<std::string, std::string>> env) {
  argv[0] = BinaryPath(argv[0]);
  Subprocess::Options o;
  o.argv = std::move(argv);
  o.env = std::move(env);
  std::string error;
  auto p = Subprocess::Start(o, &error);
  if (!p) ADD_FAILURE() << "could not start " << o.argv[0] << ": " << error;
  return p;
}

std::string Joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += l + "\n";
  return out;
}

std::string SourcePath(const std::string& relative) { return std::string(MNEMO_TEST_SOURCE_DIR) + "/" + relative; }

std::unique_ptr<Subprocess> StartReady(std::vector<std::string> argv, std::chrono::milliseconds timeout) {
  argv[0] = BinaryPath(argv[0]);
  Subprocess::Options o;
  o.argv = argv;
  o.echo_prefix = "[" + argv[0].substr(argv[0].rfind('/') + 1) + "] ";
  std::string error;
  auto p = Subprocess::Start(o, &error);
  if (!p) {
    ADD_FAILURE() << "could not start " << argv[0] << ": " << error;
    return nullptr;
  }
  if (!p->WaitForLine("mnemo-ready", timeout)) {
    ADD_FAILURE() << argv[0] << " printed no readiness line within " << timeout.count() << " ms";
    p->Stop();
    return nullptr;
  }
  return p;
}

std::string TempDir(const std::string& name) {
  const std::string base = std::string(MNEMO_TEST_BUILD_DIR) + "/test-tmp";
  mkdir(base.c_str(), 0777);
  const std::string dir = base + "/" + name + "-" + std::to_string(getpid());
  mkdir(dir.c_str(), 0777);
  return dir;
}

bool LoadConfigText(const std::string& text, const std::vector<std::string>& overrides, google::protobuf::Message* config,
                    ConfigLoader* loader, ConfigError* error) {
  static int files = 0;
  const std::string path = TempDir("config-text") + "/" + std::to_string(files++) + ".pbtxt";
  std::ofstream(path) << text;
  return loader->Load(path, overrides, config, error);
}

std::string MakeKeystore(const std::string& name, const std::vector<std::string>& extra) {
  const std::string dir = TempDir(name);
  Subprocess::Options o;
  o.argv = {"/bin/bash", SourcePath("tools/make-keystore"), dir};
  o.argv.insert(o.argv.end(), extra.begin(), extra.end());
  std::string error;
  auto p = Subprocess::Start(o, &error);
  if (!p) {
    ADD_FAILURE() << "could not run tools/make-keystore: " << error;
    return dir;
  }
  const auto rc = p->Wait(std::chrono::seconds(60));
  std::string out;
  for (const auto& l : p->Lines()) out += l + "\n";
  EXPECT_EQ(rc.value_or(-1), 0) << "tools/make-keystore failed:\n" << out;
  return dir;
}

}  // namespace mnemo::test
