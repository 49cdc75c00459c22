// The Kubernetes manifests in deploy/k8s/: valid against the Kubernetes API schemas (the
// kubernetes-models package, generated from Kubernetes' OpenAPI spec, run by node; not mnemo's
// code), and the deployment the docs describe: a discovery-server Service, trainer and feedback
// Deployments, a rollout-worker Deployment whose replica count is the worker count, and only
// config files and binaries the package installs, in an image pinned to this version.
#include <gtest/gtest.h>

#include <dirent.h>

#include <csignal>
#include <fstream>
#include <regex>
#include <set>

#include <nlohmann/json.hpp>

#include "test_support.h"

namespace mnemo {
namespace {

using namespace std::chrono_literals;

std::vector<std::string> Manifests() {
  std::vector<std::string> out;
  const std::string dir = test::SourcePath("deploy/k8s");
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d)) {
      const std::string name = e->d_name;
      if (name.size() > 5 && name.substr(name.size() - 5) == ".yaml") out.push_back(dir + "/" + name);
    }
    closedir(d);
  }
  std::sort(out.begin(), out.end());
  return out;
}

struct Validation {
  int rc = -1;
  std::string output;
  nlohmann::json result;
};

Validation Validate(const std::vector<std::string>& files) {
  Subprocess::Options o;
  o.argv = {"/usr/bin/env", "node", test::SourcePath("tools/k8s-validate/validate.mjs")};
  o.argv.insert(o.argv.end(), files.begin(), files.end());
  std::string error;
  auto p = Subprocess::Start(o, &error);
  Validation v;
  if (!p) {
    v.output = error;
    return v;
  }
  v.rc = p->Wait(60s).value_or(-1);
  for (const auto& l : p->Lines()) {
    v.output += l + "\n";
    const auto j = nlohmann::json::parse(l, nullptr, false);
    if (j.is_object() && j.contains("valid")) v.result = j;
  }
  return v;
}

TEST(Deploy, KubernetesManifestsPassTheApiSchemasAndMakeTheRolloutDeployment) {
  const auto files = Manifests();
  ASSERT_GE(files.size(), 4u);
  const auto v = Validate(files);
  ASSERT_EQ(v.rc, 0) << v.output;
  std::map<std::string, nlohmann::json> by_name;  // "Kind/name"
  for (const auto& o : v.result["objects"]) by_name[o["kind"].get<std::string>() + "/" + o["name"].get<std::string>()] = o;
  ASSERT_TRUE(by_name.count("Service/mnemo-discovery")) << v.output;
  EXPECT_EQ(by_name["Service/mnemo-discovery"]["ports"][0], "11811/UDP");
  for (const char* d : {"Deployment/mnemo-trainer", "Deployment/mnemo-feedback", "Deployment/mnemo-discovery"}) {
    ASSERT_TRUE(by_name.count(d)) << d;
    EXPECT_EQ(by_name[d]["replicas"], 1) << d << ": one of it per deployment";
  }
  ASSERT_TRUE(by_name.count("Deployment/mnemo-rollout-worker"));
  const auto& worker = by_name["Deployment/mnemo-rollout-worker"];
  EXPECT_GE(worker["replicas"].get<int>(), 1);
  EXPECT_EQ(worker["containers"], nlohmann::json({"camera-source", "memory", "planner"}));

  // The image is the Debian package installed (deploy/k8s/Dockerfile): every config file and
  // binary the commands name is one the package installs (/usr/share/mnemo/config/ is
  // deploy/config/, /usr/lib/mnemo/<s> the service), every image is pinned to this version with
  // a pull policy, and each per-worker memory and planner is kept to its pod's robot.
  const std::regex config(R"(/usr/share/mnemo/(config/[a-z_]+\.pbtxt))");
  const std::regex binary(R"(/usr/lib/mnemo/([a-z_]+))");
  const std::regex image(R"(image: ([^\s]+)\s+imagePullPolicy: IfNotPresent)");
  auto version = test::Start({"mnemo", "--version"});
  ASSERT_TRUE(version);
  ASSERT_EQ(version->Wait(10s).value_or(-1), 0);
  ASSERT_FALSE(version->Lines().empty());
  const std::string line = version->Lines().front();  // "mnemo 0.1.0 (commit ...)"
  const std::string tag = line.substr(6, line.find(' ', 6) - 6);
  int configs = 0, images = 0;
  for (const auto& f : files) {
    std::ifstream in(f);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (std::sregex_iterator it(text.begin(), text.end(), config), end; it != end; ++it, ++configs) {
      EXPECT_TRUE(std::ifstream(test::SourcePath("deploy/" + (*it)[1].str()))) << f << " names " << (*it)[0].str();
    }
    for (std::sregex_iterator it(text.begin(), text.end(), binary), end; it != end; ++it) {
      EXPECT_TRUE(std::ifstream(test::BinaryPath((*it)[1].str()))) << f << " runs " << (*it)[0].str();
    }
    for (std::sregex_iterator it(text.begin(), text.end(), image), end; it != end; ++it, ++images) {
      EXPECT_EQ((*it)[1].str(), "registry.example.com/mnemo:" + tag) << f;
    }
    EXPECT_EQ(text.find("mnemo:latest"), std::string::npos) << f << ": an unpinned image";
    if (f.find("rollout-worker") != std::string::npos) {
      const std::regex kept(R"(/(memory|planner) -c [^"]*--set robots=\$\(POD_NAME\))");
      EXPECT_EQ(std::distance(std::sregex_iterator(text.begin(), text.end(), kept), std::sregex_iterator()), 2) << text;
    }
  }
  EXPECT_GE(configs, 5);
  EXPECT_GE(images, 6) << "every container's image pinned, with its pull policy";
}

// `text` with every `from` replaced by `to`.
std::string ReplaceAll(std::string text, const std::string& from, const std::string& to) {
  for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) text.replace(at, from.size(), to);
  return text;
}

// Every container is ready for a cluster: non-root on a read-only root filesystem, with no
// privilege to gain; every mnemo service is probed through its health file. And each container's
// command, run here as the cluster would run it (the package's paths mapped to the build tree,
// /run/mnemo and /var/lib/mnemo to a temporary folder, the discovery server on a port of this
// test's own), becomes ready by its readiness probe, stays alive by its liveness probe, and stops
// on SIGTERM within its pod's grace period, its health file then saying SERVICE_STOPPING.
TEST(Deploy, EveryContainerIsNonRootProbedAndStopsOnSigtermWithinItsGracePeriod) {
  const auto v = Validate(Manifests());
  ASSERT_EQ(v.rc, 0) << v.output;
  const std::string build = test::BinaryPath("mnemo").substr(0, test::BinaryPath("mnemo").rfind("/tools/"));
  const std::string dir = test::TempDir("k8s_sigterm");
  const std::string port = std::to_string(30000 + test::TestDomain());
  const std::string domain = std::to_string(test::TestDomain());
  auto local = [&](std::string t) {
    static const std::regex service(R"(/usr/lib/mnemo/([a-z_]+))");
    t = std::regex_replace(t, service, build + "/services/$1/$1");
    for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
             {"/usr/share/mnemo/", build + "/share/mnemo/"}, {"/run/mnemo", dir}, {"/var/lib/mnemo", dir},
             {"$(POD_NAME)", "robot_k8s"}, {"mnemo-discovery.mnemo.svc.cluster.local", "127.0.0.1"},
             {"0.0.0.0", "127.0.0.1"}, {"11811", port}}) {
      t = ReplaceAll(t, from, to);
    }
    return t;
  };
  struct Running {
    std::string name;
    nlohmann::json container;
    int grace_s;
    std::unique_ptr<Subprocess> process;
  };
  std::vector<Running> running;
  // The discovery server first: every other container is its client.
  std::vector<std::pair<nlohmann::json, int>> containers;
  for (const auto& o : v.result["objects"]) {
    if (!o.contains("pod") || o["pod"].is_null()) continue;
    for (const auto& c : o["pod"]["containers"]) {
      const auto& sc = c["securityContext"];
      ASSERT_TRUE(sc.is_object()) << c["name"];
      EXPECT_EQ(sc.value("runAsNonRoot", false), true) << c["name"];
      EXPECT_GT(sc.value("runAsUser", 0), 0) << c["name"];
      EXPECT_EQ(sc.value("readOnlyRootFilesystem", false), true) << c["name"];
      EXPECT_EQ(sc.value("allowPrivilegeEscalation", true), false) << c["name"];
      const bool discovery = c["name"] == "discovery";
      if (!discovery) {
        EXPECT_TRUE(c["readiness"].is_array() && c["liveness"].is_array()) << c["name"] << ": no probes";
      }
      containers.insert(discovery ? containers.begin() : containers.end(), {c, o["pod"]["terminationGracePeriodSeconds"].get<int>()});
    }
  }
  ASSERT_GE(containers.size(), 6u);
  for (const auto& [c, grace] : containers) {
    Subprocess::Options so;
    for (const auto& a : c["command"]) so.argv.push_back(local(a.get<std::string>()));
    ASSERT_FALSE(so.argv.empty()) << c["name"];
    const bool discovery = c["name"] == "discovery";
    if (!discovery) {
      // This test's own DDS domain, as for every test here.
      if (so.argv[0] == "/bin/sh") {
        so.argv.back() += " --domain " + domain;
      } else {
        so.argv.insert(so.argv.end(), {"--domain", domain});
      }
    }
    for (const auto& [k, val] : c["env"].items()) so.env.emplace_back(k, local(val.get<std::string>()));
    so.env.emplace_back("POD_NAME", "robot_k8s");
    so.echo_prefix = "[" + c["name"].get<std::string>() + "] ";
    std::string error;
    auto p = Subprocess::Start(so, &error);
    ASSERT_TRUE(p) << c["name"] << ": " << error;
    ASSERT_TRUE(p->WaitForLine(discovery ? "Server is running" : "mnemo-ready", 30s)) << c["name"] << " never got ready";
    running.push_back({c["name"], c, grace, std::move(p)});
  }
  auto probe = [&](const nlohmann::json& command) {
    Subprocess::Options so;
    for (const auto& a : command) so.argv.push_back(local(a.get<std::string>()));
    std::string error;
    auto p = Subprocess::Start(so, &error);
    return p ? p->Wait(10s).value_or(-1) : -1;
  };
  for (auto& r : running) {
    if (r.container["readiness"].is_null()) continue;
    // Ready within a few health periods of its readiness line (the file follows each sample).
    int rc = -1;
    for (int k = 0; k < 100 && rc != 0; ++k) {
      rc = probe(r.container["readiness"]);
      if (rc != 0) r.process->WaitForLine("never printed", 100ms);
    }
    EXPECT_EQ(rc, 0) << r.name << ": the readiness probe never passed";
    EXPECT_EQ(probe(r.container["liveness"]), 0) << r.name << ": the liveness probe failed";
  }
  // SIGTERM to all at once, as the kubelet sends it to a pod's containers.
  for (auto& r : running) r.process->Signal(SIGTERM);
  for (auto& r : running) {
    const auto rc = r.process->Wait(std::chrono::seconds(r.grace_s));
    EXPECT_TRUE(rc.has_value()) << r.name << " did not stop within its " << r.grace_s << " s grace period";
    if (r.name != "discovery") {
      EXPECT_EQ(rc.value_or(-1), 0) << r.name;
    }
  }
  for (const auto& f : {"feedback", "trainer", "camera_source", "memory", "planner"}) {
    std::ifstream in(dir + "/" + f + ".health");
    std::string state;
    in >> state;
    EXPECT_EQ(state, "SERVICE_STOPPING") << f;
  }
}

// The validator can fail: a replica count that is not an integer and a container without an
// image are refused, naming the file and the field.
TEST(Deploy, TheManifestValidatorRefusesABrokenDeployment) {
  const std::string dir = test::TempDir("k8s_broken");
  std::ifstream in(test::SourcePath("deploy/k8s/rollout-worker.yaml"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string good = "replicas: 4";
  const size_t at = text.find(good);
  ASSERT_NE(at, std::string::npos);
  const std::string bad_replicas = dir + "/replicas.yaml";
  std::ofstream(bad_replicas) << std::string(text).replace(at, good.size(), "replicas: four");
  auto v = Validate({bad_replicas});
  EXPECT_EQ(v.rc, 1) << v.output;
  EXPECT_NE(v.output.find("replicas"), std::string::npos) << v.output;
  EXPECT_NE(v.output.find("replicas.yaml"), std::string::npos) << v.output;

  const std::string bad_image = dir + "/image.yaml";
  std::ofstream(bad_image) << std::regex_replace(text, std::regex("image: registry.example.com/mnemo:[0-9.]+"), "image: 42");
  v = Validate({bad_image});
  EXPECT_EQ(v.rc, 1) << v.output;
  EXPECT_NE(v.output.find("image"), std::string::npos) << v.output;
}

}  // namespace
}  // namespace mnemo
