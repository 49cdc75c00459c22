#pragma once
// The verbs of the mnemo CLI, one file each, named for the verb (tools/mnemo/<verb>.cc): each adds
// its subcommand to `app` and sets *exit_code when it runs. (`bench`, `run`, `draw`, `eval`,
// `export` and `ros2` have headers of their own.)
#include <CLI/CLI.hpp>

namespace mnemo::tools {

void AddTopicsCommand(CLI::App& app, int* exit_code);    ///< `mnemo topics`: live endpoints, or the contract
void AddEchoCommand(CLI::App& app, int* exit_code);      ///< `mnemo echo`: a topic's samples as JSON lines
void AddHzCommand(CLI::App& app, int* exit_code);        ///< `mnemo hz`: a topic's rate, bandwidth, latency
void AddRecordCommand(CLI::App& app, int* exit_code);    ///< `mnemo record`: topics to MCAP
void AddPlayCommand(CLI::App& app, int* exit_code);      ///< `mnemo play`: MCAP back onto the topics
void AddShmCleanCommand(CLI::App& app, int* exit_code);  ///< `mnemo shm-clean`: stale Fast DDS files in /dev/shm
void AddHealthCommand(CLI::App& app, int* exit_code);    ///< `mnemo health`: service health as JSON lines
void AddUpCommand(CLI::App& app, int* exit_code);        ///< `mnemo up`: the stack, kept running
void AddTaskCommand(CLI::App& app, int* exit_code);      ///< `mnemo task`: a task for a running stack

}  // namespace mnemo::tools
