// Reading and validating a PeakFilterRequest (peak_filter.h): the settings with their defaults
// (defaults.h), the stage's data on one grid with the closed loop without filters, and the axes to
// design. Every error names the field and the value.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "servotune/sdk/conic/solver.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/peak_filter.pb.h"

namespace servotune::peak_filter {

// The settings of the request with its defaults filled in.
struct Settings {
  double gain_margin_db, phase_margin_deg, beta, alpha_min, alpha_max, tolerance;
  double rho_init, eta_init, band_lower, band_upper, sample_time_s;
  conic::Backend backend;
};

StatusOr<Settings> ReadSettings(const v1::PeakFilterRequest& request);

// The discrete filter is designed as implemented on the whole grid: the grid must lie below the
// Nyquist frequency.
Status CheckNyquist(double sample_time_s, const Eigen::ArrayXd& freq_hz);

// The request's data, validated, and the closed loop without filters.
struct StageData {
  frf::Frf plant;                           // P, n x n
  std::vector<Eigen::ArrayXcd> controller;  // C_l, the diagonal (7.3)
  frf::Frf loop;                            // L = P C
  frf::Frf sensitivity;                     // S = (I + P C)^-1
  frf::Frf error;                           // e, n x 1
  frf::Frf disturbance;                     // d = S^-1 e (7.10), n x 1
  Eigen::ArrayXd interaction;               // lambda(w_k), the Perron root of |P_lm / P_mm| (7.16)
  std::string spectrum_field;               // the spectrum given: "error_spectrum" or
                                            // "disturbance_spectrum"
  int n() const { return plant.outputs; }
  int points() const { return plant.points(); }
  const Eigen::ArrayXd& freq_hz() const { return plant.freq_hz; }
  std::string AxisName(int l) const;
};

StatusOr<StageData> ReadStageData(const v1::PeakFilterRequest& request);

// An n x 1 FRF's column as a K-vector.
inline Eigen::ArrayXcd Column(const frf::Frf& x, int o) { return x.entry(o, 0); }

// The axes to design and, per plant axis, the grid index of its filter frequency (-1: none).
struct AxisSelection {
  std::vector<int> axes;
  std::vector<int> peak_index;
};

// The requested axes, or every axis whose error spectrum has a clear peak (its largest local
// maximum at least 6 dB above the median of |e_l| over [f/2, 2f]).
StatusOr<AxisSelection> SelectAxes(const v1::PeakFilterRequest& request, const StageData& stage);

}  // namespace servotune::peak_filter
