// Reading and validating a ModeShapeRequest (request.h).
#include "request.h"

#include <cmath>
#include <string>
#include <utility>

#include "defaults.h"
#include "servotune/sdk/real_matrix.h"
#include "servotune/sdk/text.h"

namespace servotune::mode_shape {
namespace {

// A decoupling matrix: non-empty, rows x cols finite values.
StatusOr<Eigen::MatrixXd> ReadDecoupling(const v1::RealMatrix& proto, const std::string& field) {
  if (proto.rows() == 0 || proto.cols() == 0) {
    return InvalidArgument(field + ".rows", Format("%u x %u is empty", proto.rows(), proto.cols()));
  }
  return ReadRealMatrix(proto, field);
}

// t_u, t_y: their sizes against the plant's and each other's, and both regular.
Status ReadDecouplings(const v1::ModeShapeRequest& request, DesignInput* in) {
  const int n_o = in->plant.outputs, n_i = in->plant.inputs;
  in->t_u = Eigen::MatrixXd::Identity(n_i, n_i);
  in->t_y = Eigen::MatrixXd::Identity(n_o, n_o);
  if (request.has_t_u()) {
    auto m = ReadDecoupling(request.t_u(), "t_u");
    if (!m.ok()) return m.status();
    in->t_u = *m;
  }
  if (request.has_t_y()) {
    auto m = ReadDecoupling(request.t_y(), "t_y");
    if (!m.ok()) return m.status();
    in->t_y = *m;
  }
  if (in->t_u.rows() != n_i) {
    return InvalidArgument(
        "t_u.rows", Format("%d, the plant has %d inputs", static_cast<int>(in->t_u.rows()), n_i));
  }
  if (in->t_y.cols() != n_o) {
    return InvalidArgument(
        "t_y.cols", Format("%d, the plant has %d outputs", static_cast<int>(in->t_y.cols()), n_o));
  }
  in->r = static_cast<int>(in->t_u.cols());
  if (in->t_y.rows() != in->r) {
    return InvalidArgument("t_y.rows", Format("%d, t_u has %d columns (the decoupled loops)",
                                              static_cast<int>(in->t_y.rows()), in->r));
  }
  // A singular decoupling has no decoupled loops to close: say so here, not as an infeasible
  // design.
  for (const auto& [name, m] : {std::pair<const char*, const Eigen::MatrixXd*>{"t_u", &in->t_u},
                                std::pair<const char*, const Eigen::MatrixXd*>{"t_y", &in->t_y}}) {
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(*m);
    const Eigen::VectorXd& sigma = svd.singularValues();
    if (sigma.size() == 0 || !(sigma(sigma.size() - 1) > 1e-12 * sigma(0))) {
      return InvalidArgument(name, Format("is singular (singular values %.3g ... %.3g): the "
                                          "decoupled loops must be independent",
                                          sigma.size() ? sigma(0) : 0.0,
                                          sigma.size() ? sigma(sigma.size() - 1) : 0.0));
    }
  }
  return Status::Ok();
}

// The target modes, the lines, the circle, the sample time and the search.
Status ReadSettings(const v1::ModeShapeRequest& request, DesignInput* in) {
  const RequestDefaults& d = kDefaults;
  const Eigen::ArrayXd& freq = in->freq_hz();
  const int grid = in->grid();
  for (int i = 0; i < request.mode_frequencies_hz_size(); ++i) {
    const double f = request.mode_frequencies_hz(i);
    const std::string field = Indexed("mode_frequencies_hz", i);
    if (!std::isfinite(f) || f < freq(0) || f > freq(grid - 1)) {
      return InvalidArgument(
          field, Format("%g is not within the grid [%g, %g] Hz", f, freq(0), freq(grid - 1)));
    }
    if (i > 0 && f <= request.mode_frequencies_hz(i - 1)) {
      return InvalidArgument(field, Format("%g is not greater than the previous %g", f,
                                           request.mode_frequencies_hz(i - 1)));
    }
  }
  in->lines = static_cast<int>(OrDefault(request.lines_per_mode(), d.lines_per_mode));
  if (in->lines > grid || in->lines > 1000) {
    return InvalidArgument("lines_per_mode",
                           Format("%d exceeds the %d grid points (or 1000)", in->lines, grid));
  }
  auto radius = CheckedOrDefault(request.circle_radius(), d.circle_radius,
                                 "is not a finite value >= 0", [](double v) { return v > 0.0; });
  if (!radius.ok()) return radius.status();
  in->radius = *radius;
  in->sample_time_s = request.sample_time_s();
  if (!std::isfinite(in->sample_time_s) || in->sample_time_s < 0.0) {
    return InvalidArgument("sample_time_s",
                           Number(in->sample_time_s) + " is not a finite value >= 0");
  }
  if (in->sample_time_s == 0.0) in->sample_time_s = in->controller.sample_time_s;
  if (in->sample_time_s == 0.0) in->sample_time_s = in->plant.sample_time_s;
  ModeShapeOptions& options = in->options;
  options.ga.population = static_cast<int>(OrDefault(request.ga().population(), d.population));
  options.ga.generations = static_cast<int>(OrDefault(request.ga().generations(), d.generations));
  options.ga.seed = request.ga().seed();
  if (options.ga.population < 2 || options.ga.population > 100000) {
    return InvalidArgument("ga.population",
                           Format("%u is not in [2, 100000]", request.ga().population()));
  }
  if (options.ga.generations < 1 || options.ga.generations > 10000 ||
      static_cast<double>(options.ga.population) * options.ga.generations > 1e7) {
    return InvalidArgument("ga.generations",
                           Format("%u is not in [1, 10000] or population x generations exceeds "
                                  "1e7 evaluations per mode",
                                  request.ga().generations()));
  }
  options.refine = OrDefault(request.has_refine(), request.refine(), d.refine);
  return Status::Ok();
}

}  // namespace

StatusOr<DesignInput> ReadRequest(const v1::ModeShapeRequest& request) {
  if (!request.has_plant()) return InvalidArgument("plant", "missing");
  if (!request.has_controller()) return InvalidArgument("controller", "missing");
  StatusOr<frf::Frf> plant = frf::FromProto(request.plant());
  if (!plant.ok()) return plant.status().WithFieldPrefix("plant");
  StatusOr<frf::Frf> controller = frf::FromProto(request.controller());
  if (!controller.ok()) return controller.status().WithFieldPrefix("controller");
  if (Status s = frf::SameGrid(*plant, *controller, "plant", "controller"); !s.ok()) return s;
  DesignInput in;
  in.plant = std::move(*plant);
  in.controller = std::move(*controller);
  in.side = request.side() == v1::ModeShapeRequest::OUTPUT ? Side::kOutput : Side::kInput;
  in.n_d = in.side == Side::kInput ? in.plant.inputs : in.plant.outputs;
  if (in.n_d < 2) {
    return InvalidArgument(
        in.side == Side::kInput ? "plant.inputs" : "plant.outputs",
        Format("%d: a mode shape needs at least 2 entries on this side", in.n_d));
  }
  if (Status s = ReadDecouplings(request, &in); !s.ok()) return s;
  if (in.controller.outputs != in.r || in.controller.inputs != in.r) {
    return InvalidArgument("controller.outputs",
                           Format("%d x %d, the decoupled loop needs %d x %d",
                                  in.controller.outputs, in.controller.inputs, in.r, in.r));
  }
  if (Status s = ReadSettings(request, &in); !s.ok()) return s;
  return in;
}

}  // namespace servotune::mode_shape
