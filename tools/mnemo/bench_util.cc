#include "bench_util.h"

#include <dirent.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <thread>

#include "core/version.h"
#include "world/rng.h"

namespace mnemo::tools {

std::pair<double, double> BootstrapMeanCi(const std::vector<double>& v, int resamples) {
  if (v.empty()) return {0.0, 0.0};
  world::Rng rng(0xb0075 + v.size());
  std::vector<double> means;
  means.reserve(resamples);
  for (int b = 0; b < resamples; ++b) {
    double sum = 0;
    for (size_t k = 0; k < v.size(); ++k) sum += v[rng.Index(v.size())];
    means.push_back(sum / v.size());
  }
  return {Percentile(means, 0.025), Percentile(means, 0.975)};
}

nlohmann::json MeanWithCi(const std::vector<double>& v) {
  const auto [lo, hi] = BootstrapMeanCi(v);
  const double mean = v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  return {{"mean", mean}, {"ci95", {lo, hi}}, {"n", v.size()}};
}

Interval CiOf(const nlohmann::json& m) {
  const auto& ci = m.at("ci95");
  return {ci.at(0).get<double>(), ci.at(1).get<double>()};
}

namespace {

// Three significant digits, no exponent: 0.93, 0.0667, 52.7, 1431.
std::string Number(double v) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  if (std::fabs(v) >= 100) {
    std::snprintf(buf, sizeof(buf), "%.0f", v);
  } else {
    std::snprintf(buf, sizeof(buf), "%.3g", v);
  }
  return buf;
}

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown";
}

}  // namespace

void BenchResults::Add(const std::string& figure, double measured, const std::string& unit, std::optional<Interval> ci,
                       const std::string& target, std::optional<bool> met) {
  nlohmann::json row = {{"figure", figure}, {"measured", measured}, {"unit", unit},
                        {"interval", ci ? nlohmann::json({ci->lo, ci->hi}) : nlohmann::json(nullptr)},
                        {"target", target}, {"met", met ? nlohmann::json(*met) : nlohmann::json(nullptr)}};
  rows_.push_back(row);
  if (met && !*met) all_met_ = false;
}

void BenchResults::AtLeast(const std::string& figure, double measured, double bound, std::optional<Interval> ci,
                           const std::string& unit) {
  Add(figure, measured, unit, ci, ">= " + Number(bound) + unit, (ci ? ci->lo : measured) >= bound);
}

void BenchResults::AtMost(const std::string& figure, double measured, double bound, std::optional<Interval> ci,
                          const std::string& unit) {
  Add(figure, measured, unit, ci, "<= " + Number(bound) + unit, (ci ? ci->hi : measured) <= bound);
}

void BenchResults::GainOf(const std::string& figure, double measured, double bound, Interval ci, double floor,
                          const std::string& unit) {
  Add(figure, measured, unit, ci, ">= " + Number(bound) + unit + ", interval > " + Number(floor) + unit,
      measured >= bound && ci.lo > floor);
}

void BenchResults::Reported(const std::string& figure, double measured, std::optional<Interval> ci, const std::string& unit) {
  Add(figure, measured, unit, ci, "", std::nullopt);
}

void BenchResults::Judged(const std::string& figure, const std::string& measured, const std::string& target, bool met) {
  rows_.push_back({{"figure", figure}, {"measured", measured}, {"unit", ""}, {"interval", nullptr}, {"target", target}, {"met", met}});
  if (!met) all_met_ = false;
}

void PrintBenchJson(nlohmann::json out, const BenchResults& results) {
  out["results"] = results.rows();
  out["meets_targets"] = results.AllMet();
  out["mnemo"] = VersionString();
  out["machine"] = {{"cores", std::thread::hardware_concurrency()}, {"cpu", CpuModel()}};
  std::cout << out.dump(2) << std::endl;
}

bool ResultsTable(const std::string& dir, std::string* table, std::string* error) {
  // The README's order: the benches users run first, then the rest by name.
  static const std::vector<std::string> kOrder = {"tasks", "memory", "perception", "search", "train", "scale", "world", "transport"};
  std::map<std::string, nlohmann::json> benches;
  DIR* d = opendir(dir.c_str());
  if (!d) {
    *error = "cannot open " + dir;
    return false;
  }
  while (dirent* e = readdir(d)) {
    const std::string name = e->d_name;
    if (name.size() < 6 || name.substr(name.size() - 5) != ".json") continue;
    const std::string path = dir + "/" + name;
    std::ifstream in(path);
    const auto j = nlohmann::json::parse(in, nullptr, false);
    if (!j.is_object() || !j.contains("benchmark") || !j["benchmark"].is_string() || !j.contains("results") ||
        !j["results"].is_array()) {
      closedir(d);
      *error = path + ": not a bench's JSON (needs \"benchmark\" and \"results\"; write it with mnemo bench ... > file)";
      return false;
    }
    benches[j["benchmark"].get<std::string>()] = j;
  }
  closedir(d);
  std::vector<std::string> names;
  for (const auto& n : kOrder) {
    if (benches.count(n)) names.push_back(n);
  }
  for (const auto& [n, j] : benches) {
    if (std::find(kOrder.begin(), kOrder.end(), n) == kOrder.end()) names.push_back(n);
  }
  std::string out = "| benchmark | figure | measured | 95% interval | target | met |\n|---|---|---|---|---|---|\n";
  for (const auto& n : names) {
    for (const auto& r : benches[n]["results"]) {
      // Targets only: a figure reported without one is in the bench's JSON and docs/benchmarks.md.
      if (r["target"].get<std::string>().empty()) continue;
      const std::string unit = r.value("unit", "");
      const auto& m = r["measured"];
      const std::string measured = m.is_number() ? Number(m.get<double>()) + unit : m.get<std::string>();
      std::string interval = "—";
      if (r["interval"].is_array()) {
        interval = "[" + Number(r["interval"][0].get<double>()) + ", " + Number(r["interval"][1].get<double>()) + "]";
      }
      const std::string target = r["target"].get<std::string>();
      const std::string met = r["met"].is_boolean() ? (r["met"].get<bool>() ? "yes" : "**no**") : "—";
      out += "| `mnemo bench " + n + "` | " + r["figure"].get<std::string>() + " | " + measured + " | " + interval + " | " +
             target + " | " + met + " |\n";
    }
  }
  *table = out;
  return true;
}

std::optional<ScratchDir> ScratchDir::Make(const std::string& bench) {
  std::string path = "/tmp/mnemo-bench-" + bench + "-XXXXXX";
  if (!mkdtemp(path.data())) {
    std::perror(("bench " + bench + ": mkdtemp").c_str());
    return std::nullopt;
  }
  return ScratchDir(path);
}

ScratchDir::~ScratchDir() {
  if (path_.empty()) return;
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

}  // namespace mnemo::tools
