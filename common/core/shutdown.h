#pragma once
// Process-wide shutdown on SIGINT/SIGTERM without async-signal-unsafe handlers: the signals are
// blocked in every thread and one thread waits for them with sigwait(). Call
// InstallShutdownHandler() first thing in main(), before any thread (Fast DDS, spdlog) starts, so
// every thread inherits the blocked mask.
#include <chrono>

namespace mnemo {

void InstallShutdownHandler();

/// True once SIGINT/SIGTERM arrived or RequestShutdown() was called.
bool ShutdownRequested();

/// Asks the process to stop, as a signal would.
void RequestShutdown();

/// Blocks until shutdown is requested or `timeout` passes; returns ShutdownRequested().
bool WaitForShutdown(std::chrono::milliseconds timeout);

/// Blocks until shutdown is requested.
void WaitForShutdown();

}  // namespace mnemo
