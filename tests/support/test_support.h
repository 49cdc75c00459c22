#pragma once
// Shared test helpers: a DDS domain of the test's own, paths of the built binaries, and starting
// real processes that are waited on by their readiness line (never by sleeping).
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/subprocess.h"

namespace mnemo::test {

/// A domain id leased for this test process (see DomainLease): tests run by `ctest -j` never
/// share one. The same id for the whole process.
int TestDomain();

/// Absolute path of a binary built by this tree ("mnemo", "camera_source", ...; the suite's
/// helper programs, "bare_participant", by their name too).
std::string BinaryPath(const std::string& name);

/// Starts `argv` (argv[0] a name for BinaryPath) with `env` added; fails the test and returns
/// nullptr when it cannot start.
std::unique_ptr<Subprocess> Start(std::vector<std::string> argv,
                                  std::vector<std::pair<std::string, std::string>> env = {});

/// Absolute path below the source tree.
std::string SourcePath(const std::string& relative);

/// Starts `argv` (argv[0] a name for BinaryPath) and waits for "mnemo-ready" on its output.
/// Fails the current test and returns nullptr when it does not come within `timeout`.
std::unique_ptr<Subprocess> StartReady(std::vector<std::string> argv,
                                       std::chrono::milliseconds timeout = std::chrono::seconds(20));

/// `lines` joined with a newline after each (a process's output, for a failure message).
std::string Joined(const std::vector<std::string>& lines);

/// A fresh directory under the build's test temp folder, removed by nobody (kept for debugging).
std::string TempDir(const std::string& name);

/// A service config as a user writes it: `text` (protobuf text format) in a fresh file, then
/// `overrides` ("a.b=value", as --set), loaded into `config` by `loader` (whose ErrorAt then names
/// the file's lines). False with `error` when the text or an override does not parse.
bool LoadConfigText(const std::string& text, const std::vector<std::string>& overrides, google::protobuf::Message* config,
                    ConfigLoader* loader, ConfigError* error);

/// A DDS-Security keystore made by tools/make-keystore in a fresh TempDir(name), `extra` its
/// further arguments; fails the test when the script fails.
std::string MakeKeystore(const std::string& name, const std::vector<std::string>& extra = {});

}  // namespace mnemo::test
