#include "figures.h"

#include <cmath>
#include <limits>
#include <numbers>

#include "servotune/sdk/text.h"

namespace servotune::report {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

std::vector<double> Values(const Eigen::ArrayXd& a) { return {a.data(), a.data() + a.size()}; }

std::vector<double> MagnitudeDb(const Eigen::ArrayXcd& h) {
  std::vector<double> db(h.size());
  for (Eigen::Index k = 0; k < h.size(); ++k) db[k] = 20.0 * std::log10(std::abs(h[k]));
  return db;
}

std::vector<double> PhaseDeg(const Eigen::ArrayXcd& h) {
  std::vector<double> deg(h.size());
  double offset = 0.0, previous = 0.0;
  for (Eigen::Index k = 0; k < h.size(); ++k) {
    const double p = std::arg(h[k]);
    if (k > 0) {
      // Unwrap: the step between neighbours is taken the short way round.
      const double step = p - previous;
      if (step > std::numbers::pi) offset -= 2 * std::numbers::pi;
      if (step < -std::numbers::pi) offset += 2 * std::numbers::pi;
    }
    previous = p;
    deg[k] = (p + offset) * 180.0 / std::numbers::pi;
  }
  // The branch engineers read a loop on: the lowest frequency's phase in (-270, 90] deg (a double
  // integrator's -180 deg, not +180).
  if (!deg.empty()) {
    const double shift = -360.0 * std::ceil((deg[0] - 90.0) / 360.0);
    for (double& d : deg) d += shift;
  }
  return deg;
}

Series Line(const std::string& name, std::vector<double> x, std::vector<double> y,
            const std::string& color, const std::string& dash) {
  Series s;
  s.name = name;
  s.x = std::move(x);
  s.y = std::move(y);
  s.color = color;
  s.dash = dash;
  return s;
}

Figure BodeFigure(const std::string& id, const std::string& title) {
  Figure f;
  f.id = id;
  f.title = title;
  f.x = {"Frequency [Hz]", true, {}};
  f.y = {{"Magnitude [dB]", false, {}}, {"Phase [deg]", false, {}}};
  return f;
}

void AddBode(Figure* bode, const std::string& name, const Eigen::ArrayXd& freq_hz,
             const Eigen::ArrayXcd& h, const std::string& color, const std::string& dash,
             const std::string& group) {
  Series magnitude = Line(name, Values(freq_hz), MagnitudeDb(h), color, dash);
  magnitude.group = group.empty() ? name : group;
  Series phase = Line(name + " (phase)", Values(freq_hz), PhaseDeg(h), color, dash);
  phase.group = magnitude.group;
  phase.row = 1;
  phase.legend = false;
  bode->series.push_back(std::move(magnitude));
  bode->series.push_back(std::move(phase));
}

Figure SpectrumFigure(const std::string& id, const std::string& title, const std::string& y_label) {
  Figure f;
  f.id = id;
  f.title = title;
  f.x = {"Frequency [Hz]", true, {}};
  f.y = {{y_label, true, {}}};
  return f;
}

Figure NyquistFigure(const std::string& id, const std::string& title,
                     std::pair<double, double> x_range, std::pair<double, double> y_range) {
  Figure f;
  f.id = id;
  f.title = title;
  f.x = {"Real part", false, x_range};
  f.y = {{"Imaginary part", false, y_range}};
  f.equal_aspect = true;
  f.sorted_x = false;
  Series minus_one = Line("-1", {-1.0}, {0.0}, "#000");
  minus_one.markers = true;
  minus_one.lines = false;
  f.series.push_back(std::move(minus_one));
  return f;
}

Series NyquistCurve(const std::string& name, const Eigen::ArrayXd& freq_hz,
                    const Eigen::ArrayXcd& h, const std::string& color, const std::string& dash) {
  Series s = Line(name, Values(h.real()), Values(h.imag()), color, dash);
  s.hover = Values(freq_hz);
  s.hover_label = "f [Hz]";
  return s;
}

Series Circle(const std::string& name, Complex centre, double radius, const std::string& color,
              const std::string& dash) {
  constexpr int kPoints = 241;
  Series s;
  s.name = name;
  s.color = color;
  s.dash = dash;
  for (int i = 0; i < kPoints; ++i) {
    const double t = 2 * std::numbers::pi * i / (kPoints - 1);
    s.x.push_back(centre.real() + radius * std::cos(t));
    s.y.push_back(centre.imag() + radius * std::sin(t));
  }
  return s;
}

Series Bands(const std::string& name, const Eigen::ArrayXcd& h, const Eigen::ArrayXd& radius,
             const std::vector<bool>& selected, int max_circles, const std::string& color) {
  constexpr int kPoints = 49;
  std::vector<int> points;
  for (Eigen::Index k = 0; k < h.size(); ++k) {
    if (selected[k]) points.push_back(static_cast<int>(k));
  }
  const int stride = std::max<int>(
      1, (static_cast<int>(points.size()) + max_circles - 1) / std::max(1, max_circles));
  Series s;
  s.name = name;
  s.color = color;
  s.width = 0.8;
  for (std::size_t j = 0; j < points.size(); j += stride) {
    const int k = points[j];
    for (int i = 0; i < kPoints; ++i) {
      const double t = 2 * std::numbers::pi * i / (kPoints - 1);
      s.x.push_back(h[k].real() + radius[k] * std::cos(t));
      s.y.push_back(h[k].imag() + radius[k] * std::sin(t));
    }
    s.x.push_back(kNaN);  // a gap between circles
    s.y.push_back(kNaN);
  }
  return s;
}

std::string Num(double x, const char* format) {
  if (std::isnan(x)) return "-";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return Format(format, x);
}

std::string Percent(double after, double before) {
  if (!(std::isfinite(after) && std::isfinite(before)) || before == 0) return "-";
  return Format("%+.1f %%", 100.0 * (after / before - 1.0));
}

}  // namespace servotune::report
