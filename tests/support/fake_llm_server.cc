// The fake model server as a process, for system tests that start the real services against it:
//   fake_llm_server --script replies.json [--port N] [--requests requests.jsonl]
// Prints "listening <port>" once it accepts requests; runs until SIGINT or SIGTERM. With
// --requests, every request body is appended to that file as one JSON line when it stops.
#include <csignal>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>

#include "core/shutdown.h"
#include "fake_llm.h"

int main(int argc, char** argv) {
  CLI::App app{"test-only OpenAI-compatible chat-completions server"};
  std::string script_path, requests_path;
  int port = 0;
  app.add_option("--script", script_path, "JSON rules (see tests/support/fake_llm.h)")->required();
  app.add_option("--port", port, "0: any free port");
  app.add_option("--requests", requests_path, "append the request bodies here on exit (JSON lines)");
  CLI11_PARSE(app, argc, argv);
  mnemo::InstallShutdownHandler();
  nlohmann::json script;
  std::string error;
  mnemo::test::FakeLlmServer server;
  if (!mnemo::test::FakeLlmServer::LoadScript(script_path, &script, &error) || !server.Start(script, port, &error)) {
    std::cerr << "fake_llm_server: " << error << "\n";
    return 2;
  }
  std::cout << "listening " << server.port() << std::endl;
  mnemo::WaitForShutdown();
  server.Stop();
  if (!requests_path.empty()) {
    std::ofstream out(requests_path, std::ios::app);
    for (const auto& r : server.requests()) out << r.dump() << "\n";
  }
  return 0;
}
