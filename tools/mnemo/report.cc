#include "report.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "home_map.h"
#include "world/home.h"

namespace mnemo::tools {
namespace {

bool MakeDir(const std::string& d, std::string* error) {
  if (mkdir(d.c_str(), 0777) == 0 || errno == EEXIST) return true;
  *error = "cannot create " + d + ": " + std::strerror(errno);
  return false;
}

std::string Escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '&': o += "&amp;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string Fixed(double v, int digits) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

// "0.83 [0.50, 1.00]" from {"mean", "ci95"}; a plain number as is.
std::string Stat(const nlohmann::json& j, int digits = 2) {
  if (j.is_number()) return Fixed(j.get<double>(), digits);
  if (!j.is_object() || !j.contains("mean")) return "–";
  std::string s = Fixed(j["mean"].get<double>(), digits);
  if (j.contains("ci95") && j["n"].get<int>() > 1) {
    s += " <span class=ci>[" + Fixed(j["ci95"][0].get<double>(), digits) + ", " +
         Fixed(j["ci95"][1].get<double>(), digits) + "]</span>";
  }
  return s;
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / v.size();
}

// A line chart as inline SVG (no script, no external library): one or two series over episodes.
std::string Chart(const std::string& title, const std::vector<double>& a, const std::string& a_name,
                  const std::vector<double>& b, const std::string& b_name, double y_max) {
  const int W = 560, H = 220, L = 44, R = 12, T = 24, B = 30;
  const size_t n = std::max(a.size(), b.size());
  auto X = [&](size_t i) { return L + (n <= 1 ? 0.0 : double(i) / (n - 1) * (W - L - R)); };
  auto Y = [&](double v) { return T + (1.0 - std::min(v, y_max) / y_max) * (H - T - B); };
  std::ostringstream s;
  s << "<svg class=chart width=" << W << " height=" << H << " role=img aria-label=\"" << Escape(title) << "\">";
  s << "<text x=" << L << " y=16 class=ct>" << Escape(title) << "</text>";
  for (int k = 0; k <= 4; ++k) {
    const double v = y_max * k / 4;
    s << "<line x1=" << L << " x2=" << W - R << " y1=" << Y(v) << " y2=" << Y(v) << " class=grid />";
    s << "<text x=" << L - 6 << " y=" << Y(v) + 4 << " class=ax text-anchor=end>" << Fixed(v, y_max < 5 ? 2 : 0)
      << "</text>";
  }
  s << "<text x=" << (W + L) / 2 << " y=" << H - 2 << " class=ax text-anchor=middle>episode</text>";
  auto series = [&](const std::vector<double>& v, const char* cls) {
    if (v.empty()) return;
    s << "<polyline class=" << cls << " points=\"";
    for (size_t i = 0; i < v.size(); ++i) s << X(i) << "," << Y(v[i]) << " ";
    s << "\" />";
    for (size_t i = 0; i < v.size(); ++i) s << "<circle class=" << cls << " cx=" << X(i) << " cy=" << Y(v[i]) << " r=3 />";
  };
  series(a, "s1");
  series(b, "s2");
  if (n <= 30) {
    for (size_t i = 0; i < n; ++i) {
      s << "<text x=" << X(i) << " y=" << H - B + 14 << " class=ax text-anchor=middle>" << i + 1 << "</text>";
    }
  }
  s << "<text x=" << W - R - 250 << " y=16 class=l1>&#9632; " << Escape(a_name) << "</text>";
  if (!b.empty()) s << "<text x=" << W - R - 110 << " y=16 class=l2>&#9632; " << Escape(b_name) << "</text>";
  s << "</svg>";
  return s.str();
}

}  // namespace

bool WriteReport(const std::string& dir, const nlohmann::json& run, const std::vector<ReportEpisode>& episodes,
                 std::string* error) {
  if (!MakeDir(dir, error) || !MakeDir(dir + "/maps", error)) return false;
  // An exploration tour has no task: no judge's verdict, no PARTNR metrics; the memory's scores,
  // the path and the maps are the report.
  const bool explore = run.value("mode", std::string("tasks")) == "explore";
  {
    std::ofstream j(dir + "/report.json");
    j << run.dump(2) << "\n";
    if (!j) {
      *error = "cannot write " + dir + "/report.json";
      return false;
    }
  }
  // Maps.
  std::vector<std::string> map_files;
  std::vector<double> node_f1, edge_f1, success, running, travel;
  for (size_t i = 0; i < episodes.size(); ++i) {
    const auto& e = episodes[i];
    const world::Home home = world::GenerateHome(e.home_seed);
    MapLayers layers;
    layers.px_per_m = 55;
    layers.path = e.path;
    if (e.truth) {
      std::vector<MapPoint> truth;
      for (const auto& o : e.truth->objects()) truth.push_back({{o.position().x(), o.position().y()}, o.id()});
      layers.truth_objects = truth;
    }
    if (e.memory) {
      for (const auto& ent : e.memory->entities()) {
        if (!ent.is_static()) layers.memory_entities.push_back({{ent.centroid().x(), ent.centroid().y()}, ent.name()});
      }
    }
    const bool ok = e.metrics.value("success", false);
    layers.title = "episode " + std::to_string(i + 1) + ", " + home.id + ": " +
                   (explore ? "exploration tour" : ok ? "SUCCESS" : "FAILED");
    const std::string file = "maps/episode" + std::to_string(i + 1) + "_home" + std::to_string(e.home_seed) + ".png";
    if (!cv::imwrite(dir + "/" + file, DrawHomeMap(home, layers))) {
      *error = "cannot write " + dir + "/" + file;
      return false;
    }
    map_files.push_back(file);
    success.push_back(ok ? 1.0 : 0.0);
    running.push_back(Mean(success));
    travel.push_back(e.metrics.value("travel_m", 0.0));
    if (e.metrics.contains("memory") && e.metrics["memory"].is_object()) {
      node_f1.push_back(e.metrics["memory"].value("node_f1", 0.0));
      edge_f1.push_back(e.metrics["memory"].value("edge_f1", 0.0));
    }
  }

  const nlohmann::json partnr = run.value("partnr", nlohmann::json::object());
  std::ostringstream h;
  const char* kNoJudge = "–";
  h << R"(<!doctype html>
<html lang=en><head><meta charset=utf-8><title>mnemo report</title>
<style>
body{font:14px/1.45 system-ui,sans-serif;margin:24px auto;max-width:1100px;color:#222;padding:0 16px}
h1{font-size:22px;margin-bottom:4px} h2{font-size:17px;margin-top:28px;border-bottom:1px solid #ddd}
table{border-collapse:collapse;margin:8px 0} td,th{border:1px solid #ccc;padding:4px 10px;text-align:left}
th{background:#f3f3f3} td.n{text-align:right;font-variant-numeric:tabular-nums} .ci{color:#777;font-size:12px}
.ok{color:#0a7a2f;font-weight:600} .bad{color:#b3261e;font-weight:600} .muted{color:#666}
figure{margin:14px 0} figcaption{color:#444;margin-top:4px} img{max-width:100%;border:1px solid #ddd}
.chart .grid{stroke:#e5e5e5} .chart .ax{font-size:11px;fill:#666} .chart .ct{font-size:13px;font-weight:600}
.chart polyline{fill:none;stroke-width:2} .s1{stroke:#1f6feb;fill:#1f6feb} .s2{stroke:#d9822b;fill:#d9822b}
.chart polyline.s1,.chart polyline.s2{fill:none} .l1{fill:#1f6feb;font-size:12px} .l2{fill:#d9822b;font-size:12px}
</style></head><body>
)";
  h << "<h1>mnemo run report</h1>\n<p class=muted>" << Escape(run.value("mode", std::string("tasks"))) << " mode, "
    << episodes.size() << " episode(s), detector <b>" << Escape(run.value("detector", std::string("?")))
    << "</b>, search <b>" << Escape(run.value("strategy", std::string("?"))) << "</b>, likelihoods: "
    << Escape(run.value("likelihood", std::string("?")))
    << ". Every number below is also in <a href=report.json>report.json</a>.</p>\n";

  h << "<h2>Metrics</h2>\n<table><tr><th>metric</th><th>value</th><th>what it means</th></tr>\n";
  auto row = [&](const std::string& name, const std::string& value, const std::string& what) {
    h << "<tr><td>" << name << "</td><td class=n>" << value << "</td><td>" << what << "</td></tr>\n";
  };
  if (!explore) {
    row("success", Stat(partnr.value("success_rate", nlohmann::json())),
        "share of episodes the judge found every goal satisfied (mean, bootstrap 95% interval)");
    row("percent complete", Stat(partnr.value("percent_complete", nlohmann::json())), "share of goal predicates satisfied");
    row("sim steps", Stat(partnr.value("sim_steps", nlohmann::json()), 1), "skill executions per episode");
    row("planning cycles", Stat(partnr.value("planning_cycles", nlohmann::json()), 1), "planner programs per episode");
    row("extraneous actions", Stat(partnr.value("extraneous_actions", nlohmann::json())),
        "moves of objects no goal named, per rearrangement");
  }
  row("search cost", Fixed(Mean(travel), 1) + " m", "distance travelled per episode (what the search minimises)");
  row("memory node F1", node_f1.empty() ? "–" : Fixed(Mean(node_f1), 2),
      "memory entities against the objects seen so far (name, category, position within 0.5 m)");
  row("memory edge F1", edge_f1.empty() ? "–" : Fixed(Mean(edge_f1), 2), "on/in relations against the truth");
  h << "</table>\n";

  h << "<h2>Episodes</h2>\n<table><tr><th>#</th><th>home</th><th>instruction</th><th>judge</th><th>complete</th>"
       "<th>steps</th><th>travel</th><th>node F1</th><th>policy</th></tr>\n";
  for (size_t i = 0; i < episodes.size(); ++i) {
    const auto& m = episodes[i].metrics;
    const bool ok = m.value("success", false);
    const bool has_mem = m.contains("memory") && m["memory"].is_object();
    h << "<tr><td class=n>" << i + 1 << "</td><td>home " << episodes[i].home_seed << "</td><td>"
      << Escape(m.value("instruction", std::string())) << "</td><td class="
      << (explore ? std::string("muted>") + kNoJudge : ok ? "ok>success" : "bad>failed") << "</td><td class=n>" << Fixed(100 * m.value("percent_complete", 0.0), 0) << "%</td><td class=n>"
      << m.value("sim_steps", 0) << "</td><td class=n>" << Fixed(m.value("travel_m", 0.0), 1) << " m</td><td class=n>"
      << (has_mem ? Fixed(m["memory"].value("node_f1", 0.0), 2) : "–") << "</td><td class=n>v"
      << m.value("policy_version", 0) << "</td></tr>\n";
  }
  h << "</table>\n";

  h << "<h2>Training curves</h2>\n<p class=muted>Success per episode and its running mean; with <code>--learn</code> "
       "the planner's likelihoods are refitted by the trainer as episodes come in (policy version in the table).</p>\n";
  h << Chart("success", success, "episode success", running, "running mean", 1.0) << "\n";
  double travel_max = 1;
  for (double t : travel) travel_max = std::max(travel_max, t * 1.1);
  h << Chart("search cost (m travelled)", travel, "travel per episode", {}, "", travel_max) << "\n";

  h << "<h2>Maps</h2>\n";
  for (size_t i = 0; i < map_files.size(); ++i) {
    h << "<figure><img src=\"" << map_files[i] << "\" alt=\"map of episode " << i + 1 << "\"><figcaption>Episode "
      << i + 1 << ": " << Escape(episodes[i].metrics.value("instruction", std::string()))
      << " Orange: where the robot really went; red dots: objects where they are at the end; blue crosses: "
         "where the memory believes objects are.</figcaption></figure>\n";
  }
  // For a headless check (tests) and a person alike: the title says whether every map loaded.
  h << R"(<script>
window.addEventListener('load', function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++;
  document.title = 'mnemo report: ' + ok + ' of ' + imgs.length + ' images loaded';
  document.body.setAttribute('data-images-loaded', ok + '/' + imgs.length);
});
</script>
</body></html>
)";
  std::ofstream out(dir + "/index.html");
  out << h.str();
  if (!out) {
    *error = "cannot write " + dir + "/index.html";
    return false;
  }
  return true;
}

}  // namespace mnemo::tools
