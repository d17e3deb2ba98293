// What a report page shows, before it is HTML: sections of tables and figures. The per-plugin
// builders (<plugin>_report.cc) fill it from a result (and its request); page_html.cc writes it.
//
// A figure holds its series at full resolution; the page decimates them for drawing only (per
// pixel column, keeping each column's extremes, recomputed from the full data on every zoom), so a
// hover read-out is always a data point and zooming in reaches every point.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace servotune::report {

struct Axis {
  std::string label;  // with its unit: "Frequency [Hz]", "|S| [dB]"
  bool log = false;
  std::optional<std::pair<double, double>> range;  // initial view (in data units)
};

struct Series {
  std::string name;
  std::vector<double> x, y;  // NaN in both: a gap (separate circles in one series)
  // Optional per-point value shown in the hover read-out beside x and y (the frequency of a
  // point of a Nyquist curve), and its label ("f [Hz]").
  std::vector<double> hover;
  std::string hover_label;
  std::vector<std::string> labels;  // optional per-point text in the hover (a machine id)
  std::string color;                // CSS colour, "" = the page's cycle
  std::string dash = "solid";       // "solid", "dash", "dot"
  std::string group;                // legend group: series that toggle together
  bool markers = false;             // markers at the points
  bool lines = true;                // a line through the points (off: markers only, a scatter)
  bool visible = true;              // false: listed in the legend, drawn when clicked
  bool legend = true;               // listed in the legend (a Bode phase row's twin is not)
  double width = 1.5;
  double opacity = 1.0;  // < 1: a lighter twin (dashes cost far more to draw on spiky data)
  int row = 0;           // which y axis of the figure (Bode: 0 magnitude, 1 phase)
};

// A horizontal or vertical reference line (a limit, a filter frequency).
struct Line {
  bool vertical = false;
  double at = 0.0;
  std::string label;
  std::string color = "#888";
  int row = 0;
};

struct Figure {
  std::string id;  // unique on the page; the PNG's file name
  std::string title;
  Axis x;
  std::vector<Axis> y = {Axis{}};  // one per row, top to bottom
  bool equal_aspect = false;       // Nyquist planes
  bool sorted_x = true;            // every series' x is increasing (frequency, time, trial)
  std::vector<Series> series;
  std::vector<Line> lines;
  std::string missing;             // non-empty: the figure cannot be drawn, and why
  std::vector<std::string> notes;  // shown under the plot
};

struct Table {
  std::string title;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string note;
  // Per row, an optional link target for the first cell (the fleet page's machine reports).
  std::vector<std::string> links;
};

struct Section {
  std::string title;
  std::string text;  // a paragraph before the tables
  std::vector<Table> tables;
  std::vector<Figure> figures;
};

// The design's verdict, from its DesignOutcome (outcome.cc).
struct OutcomeView {
  bool present = false;  // the result carries a DesignOutcome
  bool feasible = false;
  std::string explanation;
  std::string solver;  // one line: backend, termination, iterations, time
  Table metrics;       // name, scope, before, after, unit, change
  std::string report;  // the text report
};

struct Page {
  std::string title;
  std::string subtitle;  // plugin, files
  OutcomeView outcome;
  std::vector<Section> sections;
  std::vector<std::string> notices;  // what the page could not show and why, at the top
};

}  // namespace servotune::report
