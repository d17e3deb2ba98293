// The fleet page (report.h): a fleet retune's directory (index.json, FleetIndex) as one page with
// the outcome of every machine and each machine's headline figures before and after, every
// machine linked to its own report page (written beside the fleet page), and per figure a plot of
// after against before over the fleet.
#include <filesystem>
#include <fstream>
#include <map>

#include "figures.h"
#include "outcome.h"
#include "page_html.h"
#include "servotune/report/report.h"
#include "servotune/sdk/json.h"
#include "servotune/sdk/text.h"
#include "servotune/v1/fleet_index.pb.h"

namespace servotune::report {
namespace {

namespace fs = std::filesystem;

constexpr int kMaxMetricColumns = 8;

std::string FileName(const std::string& machine_id) {
  std::string name;
  for (char c : machine_id) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.';
    name += ok ? c : '_';
  }
  return (name.empty() || name[0] == '.' ? "machine_" + name : name) + ".html";
}

std::string MetricKey(const v1::Metric& m) {
  return m.scope().empty() ? m.name() : m.name() + " (" + m.scope() + ")";
}

Status WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out || !(out << text) || !out.flush())
    return InvalidArgument("--out", "cannot write '" + path + "'");
  return Status::Ok();
}

}  // namespace

Status WriteFleetReport(const std::string& dir, const std::string& out_path,
                        std::vector<std::string>* written) {
  v1::FleetIndex index;
  const std::string index_path = (fs::path(dir) / "index.json").string();
  if (Status s = ReadJsonFile(index_path, &index); !s.ok()) return s.WithFieldPrefix("--fleet");
  const fs::path out_dir = fs::path(out_path).parent_path();

  // The metric columns: every (name, scope) in order of first appearance.
  std::vector<std::string> keys;
  std::map<std::string, std::string> units;
  for (const v1::FleetEntry& e : index.machines()) {
    for (const v1::Metric& m : e.outcome().metrics()) {
      const std::string key = MetricKey(m);
      if (!units.count(key)) keys.push_back(key);
      units[key] = m.unit();
    }
  }
  Table table;
  table.title = "Machines";
  table.header = {"machine", "design", "explanation"};
  const int columns = std::min<int>(kMaxMetricColumns, static_cast<int>(keys.size()));
  for (int c = 0; c < columns; ++c) {
    table.header.push_back(keys[c] + (units[keys[c]].empty() ? "" : " [" + units[keys[c]] + "]"));
  }
  if (static_cast<int>(keys.size()) > columns) {
    table.note = Format("%d more headline figures per machine are on the machines' pages.",
                        static_cast<int>(keys.size()) - columns);
  }
  int feasible = 0, infeasible = 0, not_run = 0;
  std::map<std::string, Series> scatter;
  for (const v1::FleetEntry& e : index.machines()) {
    const bool ran = e.status().code() == v1::Status::OK && !e.result().empty();
    std::string verdict;
    if (!ran) {
      ++not_run;
      verdict = "not run: " + e.status().message();
    } else if (e.outcome().feasible()) {
      ++feasible;
      verdict = "feasible";
    } else {
      ++infeasible;
      verdict = "infeasible";
    }
    if (e.applied()) verdict += ", applied";
    std::vector<std::string> row = {e.machine_id(), verdict, e.outcome().explanation()};
    std::map<std::string, const v1::Metric*> by_key;
    for (const v1::Metric& m : e.outcome().metrics()) by_key[MetricKey(m)] = &m;
    for (int c = 0; c < columns; ++c) {
      const auto it = by_key.find(keys[c]);
      row.push_back(
          it == by_key.end() ? "" : Num(it->second->before()) + " -> " + Num(it->second->after()));
    }
    for (const auto& [key, m] : by_key) {
      Series& s = scatter[key];
      s.x.push_back(m->before());
      s.y.push_back(m->after());
      s.labels.push_back(e.machine_id());
    }
    std::string link;
    if (ran) {
      ReportOptions options;
      options.result_path = (fs::path(dir) / e.result()).string();
      if (!e.request().empty()) options.request_path = (fs::path(dir) / e.request()).string();
      options.kind = index.plugin();
      const std::string page_name = FileName(e.machine_id());
      StatusOr<std::string> html = ReportHtml(options);
      if (html.ok()) {
        const std::string page_path = (out_dir / page_name).string();
        if (Status s = WriteText(page_path, *html); !s.ok()) return s;
        written->push_back(page_path);
        link = page_name;
      } else {
        row[2] = "no page: " + html.status().ToString();
      }
    }
    table.rows.push_back(std::move(row));
    table.links.push_back(link);
  }

  Page page;
  page.title =
      Format("Fleet retune: %s on %d machines", index.plugin().c_str(), index.machines_size());
  page.subtitle = "index " + index_path +
                  (index.selection().empty() ? "" : ", selection " + index.selection()) +
                  (index.created().empty() ? "" : ", started " + index.created());
  page.outcome.present = true;
  page.outcome.feasible = infeasible == 0 && not_run == 0 && feasible > 0;
  page.outcome.explanation = Format("%d feasible, %d infeasible, %d not run, of %d machines.",
                                    feasible, infeasible, not_run, index.machines_size());
  Section machines{
      "Machines", "Each machine's name links to its own report.", {std::move(table)}, {}};
  page.sections.push_back(std::move(machines));
  Section figures{"Headline figures over the fleet", "", {}, {}};
  for (const std::string& key : keys) {
    Series& s = scatter[key];
    if (s.x.empty()) continue;
    Figure f;
    f.id = Format("fleet-%d", static_cast<int>(figures.figures.size()) + 1);
    f.title = key + ": after against before, one point per machine";
    const std::string unit = units[key].empty() ? "" : " [" + units[key] + "]";
    f.x = {"before" + unit, false, {}};
    f.y = {{"after" + unit, false, {}}};
    f.sorted_x = false;
    double lo = 0, hi = 0;
    bool first = true;
    for (double v : s.x) {
      if (!std::isfinite(v)) continue;
      lo = first ? v : std::min(lo, v);
      hi = first ? v : std::max(hi, v);
      first = false;
    }
    for (double v : s.y) {
      if (!std::isfinite(v)) continue;
      lo = first ? v : std::min(lo, v);
      hi = first ? v : std::max(hi, v);
      first = false;
    }
    s.name = "machines";
    s.markers = true;
    s.lines = false;
    f.series.push_back(std::move(s));
    if (!first) f.series.push_back(Line("after = before", {lo, hi}, {lo, hi}, "#999", "dash"));
    figures.figures.push_back(std::move(f));
  }
  if (!figures.figures.empty()) page.sections.push_back(std::move(figures));
  if (Status s = WriteText(out_path, PageHtml(page)); !s.ok()) return s;
  written->push_back(out_path);
  return Status::Ok();
}

}  // namespace servotune::report
