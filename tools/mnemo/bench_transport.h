#pragma once
// `mnemo bench transport`: one process publishes RGB-D frames on the real frame topic, another
// (this one) receives them; latency and loss for the project's QoS profile and for Fast DDS's
// defaults side by side, as one JSON object on stdout.
#include <CLI/CLI.hpp>

namespace mnemo::tools {

/// Adds `transport` (the benchmark) and `transport-publisher` (its second process, internal)
/// under the `bench` subcommand. `*exit_code` is set by whichever ran.
void AddTransportBench(CLI::App& bench, int* exit_code);

}  // namespace mnemo::tools
