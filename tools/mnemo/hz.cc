// `mnemo hz`: a topic's rate, bandwidth and latency (the writer's source timestamp to receipt).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "core/shutdown.h"
#include "dds/raw_type.h"
#include "dds_tools.h"

namespace mnemo::tools {
namespace {

struct HzOptions {
  DdsOptions dds;
  std::string topic;
  double period = 1.0;
  double seconds = 0;
  bool json = false;
};

// One reporting period's samples.
struct Window {
  int64_t samples = 0, bytes = 0;
  std::vector<double> latency_ms;
  int64_t first_ns = 0, last_ns = 0;
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(std::min<double>(v.size() - 1, std::floor(q * (v.size() - 1) + 0.5)))];
}

nlohmann::json Stats(const Window& w, double period_s) {
  nlohmann::json j = {{"samples", w.samples}, {"rate_hz", w.samples / period_s}, {"bandwidth_Bps", w.bytes / period_s}};
  if (w.samples > 0) j["mean_size_B"] = static_cast<double>(w.bytes) / w.samples;
  if (!w.latency_ms.empty()) {
    double sum = 0;
    for (double l : w.latency_ms) sum += l;
    j["latency_ms"] = {{"mean", sum / w.latency_ms.size()}, {"p50", Percentile(w.latency_ms, 0.5)},
                       {"p95", Percentile(w.latency_ms, 0.95)},
                       {"max", *std::max_element(w.latency_ms.begin(), w.latency_ms.end())}};
  }
  return j;
}

int Hz(const HzOptions& o) {
  const auto* spec = FindTopicOrExplain("hz", o.topic);
  if (!spec) return 2;
  if (o.period <= 0) {
    std::cerr << "mnemo hz: --period must be positive\n";
    return 2;
  }
  std::string error;
  auto participant = OpenToolParticipant(o.dds, "mnemo/cli hz", nullptr, &error);
  if (!participant) {
    std::cerr << "mnemo hz: " << error << "\n";
    return 1;
  }
  std::mutex m;
  Window window, total;
  auto reader = dds::RawReader::Create(
      *participant, *spec,
      [&](const dds::RawSample& s, const dds::RawMeta& meta) {
        if (!meta.valid_data) return;
        const int64_t now = NowNs();
        std::lock_guard<std::mutex> lock(m);
        for (Window* w : {&window, &total}) {
          ++w->samples;
          w->bytes += static_cast<int64_t>(s.bytes.size());
          // Latency: writer's source timestamp to now, both CLOCK_REALTIME (meaningful on one
          // host, or across hosts as far as their clocks agree).
          if (meta.source_ns > 0) w->latency_ms.push_back((now - meta.source_ns) * 1e-6);
          if (!w->first_ns) w->first_ns = now;
          w->last_ns = now;
        }
      },
      &error, /*observer=*/true);
  if (!reader) {
    std::cerr << "mnemo hz: " << error << "\n";
    return 1;
  }
  const auto start = std::chrono::steady_clock::now();
  const auto period = std::chrono::milliseconds(static_cast<int64_t>(o.period * 1000));
  while (!ShutdownRequested()) {
    if (WaitForShutdown(period)) break;
    Window w;
    {
      std::lock_guard<std::mutex> lock(m);
      std::swap(w, window);
    }
    nlohmann::json j = Stats(w, o.period);
    j["topic"] = spec->name;
    j["writers"] = reader->matched();  // so a script can tell "no samples" from "no writer yet"
    if (o.json) {
      std::cout << j.dump() << std::endl;
    } else if (w.samples == 0) {
      std::cout << spec->name << ": no samples in the last " << o.period << " s\n" << std::flush;
    } else {
      std::cout << spec->name << ": " << std::fixed << std::setprecision(2) << j["rate_hz"].get<double>() << " Hz  "
                << HumanBytes(j["bandwidth_Bps"].get<double>()) << "/s  ";
      if (j.contains("latency_ms")) {
        std::cout << "latency mean " << std::setprecision(2) << j["latency_ms"]["mean"].get<double>() << " ms, p95 "
                  << j["latency_ms"]["p95"].get<double>() << " ms";
      }
      std::cout << "  (" << w.samples << " samples)\n" << std::flush;
    }
    if (o.seconds > 0 &&
        std::chrono::steady_clock::now() - start >= std::chrono::milliseconds(static_cast<int64_t>(o.seconds * 1000))) {
      break;
    }
  }
  reader.reset();
  std::lock_guard<std::mutex> lock(m);
  const double span_s = total.samples > 1 ? (total.last_ns - total.first_ns) * 1e-9 : 0;
  nlohmann::json summary = {{"topic", spec->name}, {"summary", true}, {"samples", total.samples}};
  if (span_s > 0) {
    // Rate over the samples' own span: (n-1) intervals, not the listening time.
    summary["rate_hz"] = (total.samples - 1) / span_s;
    summary["bandwidth_Bps"] = total.bytes / span_s;
  }
  if (!total.latency_ms.empty()) summary["latency_ms"] = Stats(total, 1.0)["latency_ms"];
  if (o.json) std::cout << summary.dump() << std::endl;
  return 0;
}

}  // namespace

void AddHzCommand(CLI::App& app, int* exit_code) {
  auto h = std::make_shared<HzOptions>();
  auto* hz = app.add_subcommand("hz", "a topic's rate, bandwidth and latency (writer's source timestamp to receipt)");
  hz->add_option("topic", h->topic, "topic name")->required();
  AddDdsOptions(*hz, &h->dds);
  hz->add_option("--period", h->period, "report every this many seconds")->capture_default_str();
  hz->add_option("--seconds", h->seconds, "stop after this long (0: at Ctrl-C)");
  hz->add_flag("--json", h->json, "JSON lines, and a summary line at the end");
  hz->callback([h, exit_code] { *exit_code = Hz(*h); });
}

}  // namespace mnemo::tools
