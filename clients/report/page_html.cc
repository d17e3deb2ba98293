// Page -> HTML (page_html.h).
#include "page_html.h"

#include <map>

#include "json_text.h"

extern "C" {
extern const char servotune_report_plotly_js[], servotune_report_plotly_js_end[];
extern const char servotune_report_page_js[], servotune_report_page_js_end[];
extern const char servotune_report_page_css[], servotune_report_page_css_end[];
}

namespace servotune::report {
namespace {

// Each distinct array once, by content.
class ArrayStore {
 public:
  int Add(const std::vector<double>& values) {
    if (values.empty()) return -1;
    auto [it, inserted] = index_.emplace(values, static_cast<int>(arrays_.size()));
    if (inserted) arrays_.push_back(&it->first);
    return it->second;
  }
  std::string Json() const {
    std::string out = "[";
    for (std::size_t i = 0; i < arrays_.size(); ++i) {
      if (i) out += ",\n";
      out += '"' + Float64Base64(*arrays_[i]) + '"';
    }
    return out + "]";
  }

 private:
  std::map<std::vector<double>, int> index_;
  std::vector<const std::vector<double>*> arrays_;
};

std::string AxisJson(const Axis& a) {
  std::string out = "{\"label\":" + JsonString(a.label) + ",\"log\":" + (a.log ? "true" : "false");
  if (a.range) {
    out += ",\"range\":[" + JsonNumber(a.range->first) + "," + JsonNumber(a.range->second) + "]";
  }
  return out + "}";
}

std::string SeriesJson(const Series& s, ArrayStore* arrays) {
  std::string out = "{\"name\":" + JsonString(s.name);
  out += ",\"x\":" + std::to_string(arrays->Add(s.x));
  out += ",\"y\":" + std::to_string(arrays->Add(s.y));
  out += ",\"hover\":" + std::to_string(arrays->Add(s.hover));
  out += ",\"hover_label\":" + JsonString(s.hover_label);
  out += ",\"labels\":[";
  for (std::size_t i = 0; i < s.labels.size(); ++i) {
    if (i) out += ',';
    out += JsonString(s.labels[i]);
  }
  out += "]";
  out += ",\"color\":" + JsonString(s.color);
  out += ",\"dash\":" + JsonString(s.dash);
  out += ",\"group\":" + JsonString(s.group);
  out += std::string(",\"markers\":") + (s.markers ? "true" : "false");
  out += std::string(",\"lines\":") + (s.lines ? "true" : "false");
  out += std::string(",\"visible\":") + (s.visible ? "true" : "false");
  out += std::string(",\"legend\":") + (s.legend ? "true" : "false");
  out += ",\"width\":" + JsonNumber(s.width);
  out += ",\"opacity\":" + JsonNumber(s.opacity);
  out += ",\"row\":" + std::to_string(s.row);
  return out + "}";
}

std::string FigureJson(const Figure& f, ArrayStore* arrays) {
  std::string out = "{\"id\":" + JsonString(f.id) + ",\"title\":" + JsonString(f.title);
  out += ",\"x\":" + AxisJson(f.x) + ",\"y\":[";
  for (std::size_t i = 0; i < f.y.size(); ++i) {
    if (i) out += ',';
    out += AxisJson(f.y[i]);
  }
  out += std::string("],\"equal_aspect\":") + (f.equal_aspect ? "true" : "false");
  out += std::string(",\"sorted_x\":") + (f.sorted_x ? "true" : "false");
  out += ",\"missing\":" + JsonString(f.missing) + ",\"series\":[";
  for (std::size_t i = 0; i < f.series.size(); ++i) {
    if (i) out += ",";
    out += SeriesJson(f.series[i], arrays);
  }
  out += "],\"lines\":[";
  for (std::size_t i = 0; i < f.lines.size(); ++i) {
    const Line& l = f.lines[i];
    if (i) out += ",";
    out += std::string("{\"vertical\":") + (l.vertical ? "true" : "false") +
           ",\"at\":" + JsonNumber(l.at) + ",\"label\":" + JsonString(l.label) +
           ",\"color\":" + JsonString(l.color) + ",\"row\":" + std::to_string(l.row) + "}";
  }
  return out + "]}";
}

void AppendTable(const Table& t, const std::string& id, std::string* html) {
  *html += "<div class=\"table\"";
  if (!id.empty()) *html += " id=\"" + EscapeHtml(id) + "\"";
  *html += ">";
  if (!t.title.empty()) *html += "<h3>" + EscapeHtml(t.title) + "</h3>";
  *html += "<table><thead><tr>";
  for (const std::string& h : t.header) *html += "<th>" + EscapeHtml(h) + "</th>";
  *html += "</tr></thead><tbody>\n";
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    *html += "<tr>";
    for (std::size_t c = 0; c < t.rows[r].size(); ++c) {
      const std::string cell = EscapeHtml(t.rows[r][c]);
      const bool link = c == 0 && r < t.links.size() && !t.links[r].empty();
      *html += "<td>" +
               (link ? "<a href=\"" + EscapeHtml(t.links[r]) + "\">" + cell + "</a>" : cell) +
               "</td>";
    }
    *html += "</tr>\n";
  }
  *html += "</tbody></table>";
  if (!t.note.empty()) *html += "<p class=\"note\">" + EscapeHtml(t.note) + "</p>";
  *html += "</div>\n";
}

void AppendOutcome(const OutcomeView& o, std::string* html) {
  const char* state = !o.present ? "unknown" : o.feasible ? "feasible" : "infeasible";
  *html += std::string("<section id=\"outcome\" class=\"outcome ") + state + "\"><h2>Outcome</h2>";
  if (!o.present) {
    *html +=
        "<p class=\"verdict\">No outcome</p><p>This result carries no DesignOutcome "
        "(it was written by a servotune from before the one result contract), so the page "
        "cannot say whether the design is feasible.</p>";
  } else {
    *html +=
        std::string("<p class=\"verdict\">") + (o.feasible ? "Feasible" : "Infeasible") + "</p>";
    if (!o.explanation.empty())
      *html += "<p class=\"explanation\">" + EscapeHtml(o.explanation) + "</p>";
    if (!o.solver.empty()) *html += "<p class=\"solver\">" + EscapeHtml(o.solver) + "</p>";
    if (!o.metrics.rows.empty()) AppendTable(o.metrics, "metrics", html);
  }
  *html += "</section>\n";
}

void AppendFigure(const Figure& f, std::string* html) {
  *html += "<figure class=\"figure" + std::string(f.missing.empty() ? "" : " missing") +
           "\" id=\"fig-" + EscapeHtml(f.id) + "\" data-figure=\"" + EscapeHtml(f.id) + "\">";
  *html += "<figcaption>" + EscapeHtml(f.title) + "</figcaption>";
  if (f.missing.empty()) {
    *html += "<div class=\"plot\"></div>";
  } else {
    *html += "<p class=\"absent\">Not shown: " + EscapeHtml(f.missing) + "</p>";
  }
  *html += "<p class=\"drawing\" hidden></p>";
  for (const std::string& n : f.notes) *html += "<p class=\"note\">" + EscapeHtml(n) + "</p>";
  *html += "</figure>\n";
}

}  // namespace

std::string_view PlotlyJs() {
  return {servotune_report_plotly_js,
          static_cast<std::size_t>(servotune_report_plotly_js_end - servotune_report_plotly_js)};
}
std::string_view PageJs() {
  return {servotune_report_page_js,
          static_cast<std::size_t>(servotune_report_page_js_end - servotune_report_page_js)};
}
std::string_view PageCss() {
  return {servotune_report_page_css,
          static_cast<std::size_t>(servotune_report_page_css_end - servotune_report_page_css)};
}

std::string EscapeHtml(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string PageHtml(const Page& page) {
  std::string html = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n";
  html += "<meta name=\"generator\" content=\"servotune report\">\n";
  html += "<title>" + EscapeHtml(page.title) + "</title>\n<style>\n";
  html += PageCss();
  html += "</style></head><body>\n<header><h1>" + EscapeHtml(page.title) + "</h1>";
  if (!page.subtitle.empty()) html += "<p class=\"subtitle\">" + EscapeHtml(page.subtitle) + "</p>";
  html += "</header>\n<main>\n";
  AppendOutcome(page.outcome, &html);
  if (!page.notices.empty()) {
    html += "<section class=\"notices\">";
    for (const std::string& n : page.notices) html += "<p>" + EscapeHtml(n) + "</p>";
    html += "</section>\n";
  }
  ArrayStore arrays;
  std::string figures = "[";
  bool first_figure = true;
  for (const Section& s : page.sections) {
    html += "<section class=\"part\"><h2>" + EscapeHtml(s.title) + "</h2>\n";
    if (!s.text.empty()) html += "<p>" + EscapeHtml(s.text) + "</p>\n";
    for (const Table& t : s.tables) AppendTable(t, "", &html);
    if (!s.figures.empty()) html += "<div class=\"figures\">\n";
    for (const Figure& f : s.figures) {
      AppendFigure(f, &html);
      figures += (first_figure ? "" : ",\n") + FigureJson(f, &arrays);
      first_figure = false;
    }
    if (!s.figures.empty()) html += "</div>\n";
    html += "</section>\n";
  }
  figures += "]";
  if (!page.outcome.report.empty()) {
    html += "<details class=\"text-report\"><summary>Text report</summary><pre>" +
            EscapeHtml(page.outcome.report) + "</pre></details>\n";
  }
  html += "</main>\n<script>\n";
  html += PlotlyJs();
  html +=
      "\n</script>\n<script id=\"report-data\" type=\"application/json\">{\"figures\":" + figures +
      ",\n\"arrays\":" + arrays.Json() + "}</script>\n<script>\n";
  html += PageJs();
  html += "\n</script>\n</body></html>\n";
  return html;
}

}  // namespace servotune::report
