// The figure kinds the plugin pages share: Bode (magnitude and phase over frequency), Nyquist
// planes with circles and Gershgorin bands, magnitude spectra; and number formatting for tables.
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <string>
#include <vector>

#include "page_model.h"

namespace servotune::report {

using Complex = std::complex<double>;

std::vector<double> Values(const Eigen::ArrayXd& a);
// 20 log10 |h| [dB]; the phase of h unwrapped along the array [deg].
std::vector<double> MagnitudeDb(const Eigen::ArrayXcd& h);
std::vector<double> PhaseDeg(const Eigen::ArrayXcd& h);

Series Line(const std::string& name, std::vector<double> x, std::vector<double> y,
            const std::string& color = "", const std::string& dash = "solid");

// Magnitude [dB] (row 0) and phase [deg] (row 1) over frequency [Hz, log].
Figure BodeFigure(const std::string& id, const std::string& title);
void AddBode(Figure* bode, const std::string& name, const Eigen::ArrayXd& freq_hz,
             const Eigen::ArrayXcd& h, const std::string& color = "",
             const std::string& dash = "solid", const std::string& group = "");

// A magnitude over frequency, both axes logarithmic: |x| [unit].
Figure SpectrumFigure(const std::string& id, const std::string& title, const std::string& y_label);

// The complex plane, equal aspect, viewed around -1 (x_range, y_range), with -1 marked.
Figure NyquistFigure(const std::string& id, const std::string& title,
                     std::pair<double, double> x_range = {-3.0, 1.0},
                     std::pair<double, double> y_range = {-2.0, 2.0});
// The curve h(j w) with its frequency in the hover read-out.
Series NyquistCurve(const std::string& name, const Eigen::ArrayXd& freq_hz,
                    const Eigen::ArrayXcd& h, const std::string& color,
                    const std::string& dash = "solid");
// |z - centre| = radius.
Series Circle(const std::string& name, Complex centre, double radius, const std::string& color,
              const std::string& dash = "dash");
// One circle |z - h_k| = radius_k per selected grid point k (every `stride`-th of those with
// selected[k]), as one series with gaps: the Gershgorin bands (M 1.11, 7.17) around a loop.
Series Bands(const std::string& name, const Eigen::ArrayXcd& h, const Eigen::ArrayXd& radius,
             const std::vector<bool>& selected, int max_circles, const std::string& color);

// Table cells: "%.4g", "inf" for infinities, "-" for NaN.
std::string Num(double x, const char* format = "%.4g");
std::string Percent(double after, double before);  // "-35.2 %"

}  // namespace servotune::report
