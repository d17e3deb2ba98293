#include "result.h"

#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "servotune/sdk/real_matrix.h"
#include "servotune/sdk/text.h"

namespace servotune::multirate_ff {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Short(double v) { return Format("%.4g", v); }

std::string ComplexText(std::complex<double> z) {
  if (std::abs(z.imag()) < 1e-12 * std::max(1.0, std::abs(z.real()))) return Short(z.real());
  return Short(z.real()) + (z.imag() < 0 ? "-" : "+") + Short(std::abs(z.imag())) + "j";
}

void WriteEvaluation(const Evaluation& e, const Eigen::MatrixXd& gain,
                     v1::MultirateFfEvaluation* out) {
  for (size_t o = 0; o < e.rms.size(); ++o) {
    out->add_error_rms(e.rms[o]);
    out->add_error_max(e.max[o]);
    out->add_error_rms_on_sample(e.rms_on_sample[o]);
  }
  WriteRealMatrix(e.error, out->mutable_error());
  if (gain.size() > 0) WriteRealMatrix(gain, out->mutable_gain());
  out->set_state_tracking_error(e.state_tracking_error);
}

// The sum over outputs of RMS^2 (the stacked continuous error), the figure designs are ranked by.
double Total(const google::protobuf::RepeatedField<double>& rms) {
  double sum = 0.0;
  for (double r : rms) sum += r * r;
  return sum;
}

}  // namespace

ResultWriter::ResultWriter(const v1::MultirateFfRequest& request, const Model& model,
                           const Model* true_model, int samples, int fine_steps,
                           const std::vector<double>& gain_grid, v1::MultirateFfResult* result)
    : request_(request), model_(model), true_model_(true_model), result_(result) {
  result_->set_samples(static_cast<uint32_t>(samples));
  result_->set_fine_steps(static_cast<uint32_t>(fine_steps));
  for (double f : gain_grid) result_->add_gain_freq_hz(f);
}

std::string ResultWriter::OutputName(int o) const {
  if (o < request_.output_names_size()) return request_.output_names(o);
  std::string name = "y";  // (appended: GCC 12 warns falsely on "y" + std::string&&)
  return name.append(std::to_string(o));
}

std::string ResultWriter::OutputUnit(int o) const {
  return o < request_.output_units_size() ? request_.output_units(o) : "";
}

void ResultWriter::Zeros(const Eigen::VectorXcd& continuous, const DiscreteZeros* discrete) {
  std::string text = "continuous zeros [rad/s]:";
  for (Eigen::Index i = 0; i < continuous.size(); ++i) {
    result_->add_continuous_zeros_re(continuous[i].real());
    result_->add_continuous_zeros_im(continuous[i].imag());
    text.append(" ").append(ComplexText(continuous[i]));
  }
  if (continuous.size() == 0) text += " none";
  if (discrete != nullptr) {
    text += "\nzeros of G~_d (2.82):";
    for (Eigen::Index i = 0; i < discrete->zeros.size(); ++i) {
      result_->add_discrete_zeros_re(discrete->zeros[i].real());
      result_->add_discrete_zeros_im(discrete->zeros[i].imag());
      result_->add_discrete_zero_intrinsic(discrete->intrinsic[i]);
      text.append(" ").append(ComplexText(discrete->zeros[i]));
      text.append(discrete->intrinsic[i] ? " (intrinsic)" : " (discretization)");
    }
  }
  zero_text_ = text + "\n";
}

void ResultWriter::Warn(std::string warning) { result_->add_warnings(std::move(warning)); }

void ResultWriter::AddDesign(const Approach& approach, const BuiltLaw& built,
                             const Eigen::MatrixXd& u, const Evaluation& design,
                             const Evaluation* truth, const Eigen::MatrixXd& gain_design,
                             const Eigen::MatrixXd& gain_true,
                             const std::vector<std::vector<double>>& candidate_rms) {
  const FeedforwardLaw& law = built.law;
  v1::MultirateFfDesign* d = result_->add_designs();
  d->set_name(approach.name);
  d->set_kind(approach.kind);
  d->set_description(law.description);
  d->set_lifting_samples(static_cast<uint32_t>(law.frame_samples));
  d->set_reference_sample_time_s(law.frame_samples * request_.sample_time_s());
  for (int sigma : law.multiplicities) d->add_multiplicities(static_cast<uint32_t>(sigma));
  d->set_sigma_c1(law.sigma_c1);
  WriteRealMatrix(u, d->mutable_feedforward());
  for (Eigen::Index l = 0; l < u.rows(); ++l) {
    d->add_feedforward_rms(std::sqrt(u.row(l).squaredNorm() / std::max<Eigen::Index>(1, u.cols())));
    d->add_feedforward_max(u.cols() ? u.row(l).cwiseAbs().maxCoeff() : 0.0);
  }
  WriteEvaluation(design, gain_design, d->mutable_design_model());
  if (truth != nullptr) WriteEvaluation(*truth, gain_true, d->mutable_true_model());
  for (Eigen::Index i = 0; i < law.controller_poles.size(); ++i) {
    d->add_controller_poles_re(law.controller_poles[i].real());
    d->add_controller_poles_im(law.controller_poles[i].imag());
  }
  d->set_d_star_mr(law.d_star_mr);
  for (const std::string& w : law.warnings) d->add_warnings(w);
  if (result_->multiplicity_sets_size() == 0) {
    for (size_t c = 0; c < built.candidates.size(); ++c) {
      const MultiplicityCandidate& candidate = built.candidates[c];
      v1::MultirateFfMultiplicitySet* set = result_->add_multiplicity_sets();
      for (int sigma : candidate.multiplicities)
        set->add_multiplicities(static_cast<uint32_t>(sigma));
      set->set_lifting_samples(static_cast<uint32_t>(candidate.frame_samples));
      set->set_sigma_c1(candidate.sigma_c1);
      set->set_admissible(candidate.admissible);
      set->set_reason(candidate.reason);
      for (double r : candidate_rms[c]) set->add_error_rms(r);
      set->set_chosen(candidate.admissible && candidate.multiplicities == law.multiplicities);
    }
  }
}

void ResultWriter::Finish() {
  int best = -1;
  double best_total = std::numeric_limits<double>::infinity();
  const bool by_true = true_model_ != nullptr;
  for (int i = 0; i < result_->designs_size(); ++i) {
    const v1::MultirateFfDesign& d = result_->designs(i);
    const double total = Total(by_true ? d.true_model().error_rms() : d.design_model().error_rms());
    // Ties to round-off (M 2.101's cases 5 = 7, 6 = 8) go to the earlier design.
    if (std::isfinite(total) && total < best_total * (1.0 - 1e-9)) {
      best_total = total;
      best = i;
    }
  }
  v1::DesignOutcome* outcome = result_->mutable_outcome();
  outcome->set_feasible(best >= 0);
  if (best >= 0) {
    result_->set_best(static_cast<uint32_t>(best));
    result_->set_best_by(by_true ? "true model" : "design model");
  } else {
    outcome->set_explanation("no design gave a finite continuous-time error");
  }
  WriteReport(best);
  WriteMetrics(best);
}

void ResultWriter::WriteReport(int best) {
  std::ostringstream r;
  const lti::StateSpace& c = model_.continuous;
  r << "multirate_ff: "
    << (c.inputs() == 1 ? "SISO" : std::to_string(c.inputs()) + "x" + std::to_string(c.inputs()))
    << " model of order " << c.states()
    << (model_.modal ? " (modal, " + std::to_string(model_.modes) + " modes)" : "")
    << ", delta = " << request_.sample_time_s() << " s, K = " << result_->samples()
    << " samples, e(t) on delta/" << result_->fine_steps() << " (M 2.5)";
  if (true_model_ != nullptr) r << "; true model of order " << true_model_->states();
  r << "\n" << zero_text_;
  const std::string unit = OutputUnit(0).empty() ? "" : " [" + OutputUnit(0) + "]";
  r << "\n  #  " << std::left << std::setw(30) << "approach" << std::right << std::setw(4) << "N"
    << std::setw(13) << "RMS e design" << std::setw(13) << "max e design";
  if (true_model_ != nullptr) r << std::setw(13) << "RMS e true" << std::setw(13) << "max e true";
  r << std::setw(12) << "max |u|" << std::setw(11) << "tracking"
    << "   (errors" << unit << ", summed over outputs as sqrt(sum RMS^2))\n";
  auto stacked = [](const google::protobuf::RepeatedField<double>& v, bool max) {
    double s = 0.0;
    for (double x : v) s = max ? std::max(s, x) : s + x * x;
    return max ? s : std::sqrt(s);
  };
  for (int i = 0; i < result_->designs_size(); ++i) {
    const v1::MultirateFfDesign& d = result_->designs(i);
    double umax = 0.0;
    for (double x : d.feedforward_max()) umax = std::max(umax, x);
    r << std::setw(3) << i << "  " << std::left << std::setw(30) << d.name().substr(0, 29)
      << std::right << std::setw(4) << d.lifting_samples() << std::setw(13)
      << Short(stacked(d.design_model().error_rms(), false)) << std::setw(13)
      << Short(stacked(d.design_model().error_max(), true));
    if (true_model_ != nullptr)
      r << std::setw(13) << Short(stacked(d.true_model().error_rms(), false)) << std::setw(13)
        << Short(stacked(d.true_model().error_max(), true));
    r << std::setw(12) << Short(umax) << std::setw(11)
      << Short(d.design_model().state_tracking_error()) << (i == best ? "  <- best" : "") << "\n";
  }
  r << "(tracking: the largest error of the tracked states at the frames, relative; single rate: "
       "the output at every sample)\n";
  for (int i = 0; i < result_->designs_size(); ++i) {
    const v1::MultirateFfDesign& d = result_->designs(i);
    r << "  " << i << " " << d.name() << ": " << d.description();
    if (d.controller_poles_re_size() > 0) {
      r << "; feedforward poles";
      for (int p = 0; p < d.controller_poles_re_size(); ++p)
        r << " " << ComplexText({d.controller_poles_re(p), d.controller_poles_im(p)});
    }
    r << "\n";
    for (const std::string& w : d.warnings()) r << "     warning: " << w << "\n";
  }
  if (result_->multiplicity_sets_size() > 0) {
    r << "input multiplicities (M 3.4.3), chosen by the largest sigma_c1(B):\n";
    for (const v1::MultirateFfMultiplicitySet& s : result_->multiplicity_sets()) {
      std::string set = "(";
      for (int l = 0; l < s.multiplicities_size(); ++l)
        set += (l ? ", " : "") + std::to_string(s.multiplicities(l));
      r << "  " << std::left << std::setw(12) << set + ")" << std::right;
      if (s.admissible()) {
        r << " N = " << s.lifting_samples() << "  sigma_c1 = " << std::setw(10)
          << Short(s.sigma_c1()) << "  RMS e design";
        for (double e : s.error_rms()) r << " " << Short(e);
        r << (s.chosen() ? "  <- chosen" : "");
      } else {
        r << " refused: " << s.reason();
      }
      r << "\n";
    }
  }
  if (best >= 0) {
    r << "best: " << result_->designs(best).name() << " (the smallest RMS through the "
      << result_->best_by() << ")\n";
  } else {
    r << "no design: " << result_->outcome().explanation() << "\n";
  }
  for (const std::string& w : result_->warnings()) r << "warning: " << w << "\n";
  result_->mutable_outcome()->set_report(r.str());
}

void ResultWriter::WriteMetrics(int best) {
  if (best < 0) return;
  const v1::MultirateFfDesign& after = result_->designs(best);
  const v1::MultirateFfDesign* before = nullptr;
  for (const v1::MultirateFfDesign& d : result_->designs())
    if (d.kind() == "single_rate" && before == nullptr) before = &d;
  v1::DesignOutcome* outcome = result_->mutable_outcome();
  auto add = [&](const std::string& name, const std::string& scope, const std::string& unit,
                 double b, double a, v1::Metric::Better better) {
    v1::Metric* m = outcome->add_metrics();
    m->set_name(name);
    m->set_scope(scope);
    m->set_unit(unit);
    m->set_before(b);
    m->set_after(a);
    m->set_better(better);
  };
  for (int o = 0; o < after.design_model().error_rms_size(); ++o) {
    const std::string name = OutputName(o), unit = OutputUnit(o);
    for (const auto& [evaluation, model] :
         {std::pair{&v1::MultirateFfDesign::design_model, "design model"},
          std::pair{&v1::MultirateFfDesign::true_model, "true model"}}) {
      if (std::string(model) == "true model" && true_model_ == nullptr) continue;
      const v1::MultirateFfEvaluation& a = (after.*evaluation)();
      const double rms_before = before ? (before->*evaluation)().error_rms(o) : kNaN;
      const double max_before = before ? (before->*evaluation)().error_max(o) : kNaN;
      add("error_rms", name + " (" + model + ")", unit, rms_before, a.error_rms(o),
          v1::Metric::LOWER);
      add("error_max", name + " (" + model + ")", unit, max_before, a.error_max(o),
          v1::Metric::LOWER);
    }
  }
  if (std::isfinite(after.sigma_c1()) && after.multiplicities_size() > 1)
    add("sigma_c1", "B", "", kNaN, after.sigma_c1(), v1::Metric::HIGHER);
}

}  // namespace servotune::multirate_ff
