// The ilc pages (M ch. 4-5): a run of trials (servotune-sim ilc --out, IlcSimRun) shows the RMS
// error per trial (log), the first and last trials' error traces and the parameters per trial; a
// single update (IlcResult) shows its error traces (e_j from the request, the predicted e_{j+1}
// of M 5.31), the feedforward u_ff for the next trial and the parameter table.
#include <cmath>

#include "builders.h"
#include "figures.h"
#include "servotune/sdk/text.h"

namespace servotune::report {
namespace {

// Row o of a row-major RealMatrix.
std::vector<double> Row(const v1::RealMatrix& m, int o) {
  const int cols = static_cast<int>(m.cols());
  return {m.data().begin() + o * cols, m.data().begin() + (o + 1) * cols};
}

std::vector<double> Times(int samples, double sample_time_s) {
  std::vector<double> t(samples);
  for (int k = 0; k < samples; ++k) t[k] = k * (sample_time_s > 0 ? sample_time_s : 1.0);
  return t;
}

bool Usable(const v1::RealMatrix& m) {
  return m.rows() > 0 && m.cols() > 0 && m.data_size() == static_cast<int>(m.rows() * m.cols());
}

std::string Name(const google::protobuf::RepeatedPtrField<std::string>& names, int i,
                 const char* fallback) {
  return i < names.size() && !names[i].empty() ? names[i] : Format("%s %d", fallback, i + 1);
}

// " [m, rad]": the outputs' units for an axis label, "" when there are none.
std::string Units(const google::protobuf::RepeatedPtrField<std::string>& units) {
  std::string joined;
  for (const std::string& u : units) {
    if (u.empty()) continue;
    if (!joined.empty()) joined += ", ";
    joined += u;
  }
  return joined.empty() ? "" : " [" + joined + "]";
}

Figure TimeFigure(const std::string& id, const std::string& title, const std::string& y,
                  double sample_time_s) {
  Figure f;
  f.id = id;
  f.title = title;
  f.x = {sample_time_s > 0 ? "Time [s]" : "Sample", false, {}};
  f.y = {{y, false, {}}};
  return f;
}

}  // namespace

Status BuildIlcRunPage(const v1::IlcSimRun& run, Page* page) {
  const int trials = run.trials_size();
  page->title = Format("ILC trials: %d trials, %s structure, %s differentiator", trials,
                       run.structure().c_str(), run.differentiator().c_str());
  Table summary;
  summary.title = "RMS of the continuous error e(t), first and last trial";
  summary.header = {"output", "trial 0",           Format("trial %d", trials ? trials - 1 : 0),
                    "change", "on-sample trial 0", "on-sample last"};
  for (int o = 0; o < run.outputs_size(); ++o) {
    if (trials == 0 || run.trials(0).rms_continuous_size() <= o) break;
    const v1::IlcSimTrial& first = run.trials(0);
    const v1::IlcSimTrial& last = run.trials(trials - 1);
    summary.rows.push_back({run.outputs(o), Num(first.rms_continuous(o)),
                            Num(last.rms_continuous(o)),
                            Percent(last.rms_continuous(o), first.rms_continuous(o)),
                            Num(first.rms_on_sample(o)), Num(last.rms_on_sample(o))});
  }
  summary.note = Format(
      "Mode %s. Convergence condition (5.38) of the last update: %s (< 1: "
      "monotonic). RMS never increased: %s per output, %s in total.",
      run.mode().c_str(), Num(run.convergence_value()).c_str(), run.monotonic_rms() ? "yes" : "no",
      run.monotonic_total() ? "yes" : "no");
  page->sections.push_back(Section{"Trials", "", {std::move(summary)}, {}});

  Figure rms;
  rms.id = "rms";
  rms.title = "RMS error per trial";
  rms.x = {"Trial", false, {}};
  rms.y = {{"RMS e" + Units(run.output_units()), true, {}}};
  std::vector<double> index;
  for (const v1::IlcSimTrial& t : run.trials()) index.push_back(t.trial());
  for (int o = 0; o < run.outputs_size(); ++o) {
    const std::string unit = o < run.output_units_size() ? " [" + run.output_units(o) + "]" : "";
    std::vector<double> continuous, on_sample;
    for (const v1::IlcSimTrial& t : run.trials()) {
      continuous.push_back(o < t.rms_continuous_size() ? t.rms_continuous(o) : NAN);
      on_sample.push_back(o < t.rms_on_sample_size() ? t.rms_on_sample(o) : NAN);
    }
    Series c = Line(run.outputs(o) + " e(t)" + unit, index, continuous);
    c.group = run.outputs(o);
    c.markers = true;
    Series s = Line(run.outputs(o) + " at the samples", index, on_sample, "", "dot");
    s.group = run.outputs(o);
    rms.series.push_back(std::move(c));
    rms.series.push_back(std::move(s));
  }

  Figure parameters;
  parameters.id = "parameters";
  parameters.title = "Parameters theta per trial, relative to the last trial's";
  parameters.x = {"Trial", false, {}};
  parameters.y = {{"theta_j / theta_last", false, {}}};
  const int n_theta = trials ? run.trials(trials - 1).theta_size() : 0;
  for (int p = 0; p < n_theta; ++p) {
    const double last = run.trials(trials - 1).theta(p);
    std::vector<double> relative, value;
    for (const v1::IlcSimTrial& t : run.trials()) {
      const double v = p < t.theta_size() ? t.theta(p) : NAN;
      value.push_back(v);
      relative.push_back(last != 0 ? v / last : NAN);
    }
    Series s = Line(p < run.parameter_names_size() ? run.parameter_names(p) : Format("theta %d", p),
                    index, relative);
    s.hover = value;
    s.hover_label = "theta";
    parameters.series.push_back(std::move(s));
  }
  if (n_theta == 0) parameters.missing = "the run learned no parameters (lifted mode)";

  Figure traces = TimeFigure("error-traces", "Error traces of the first and the last trial",
                             "e" + Units(run.output_units()), run.sample_time_s());
  if (Usable(run.first_trial_error()) && Usable(run.last_trial_error())) {
    const int n = static_cast<int>(run.first_trial_error().cols());
    for (int o = 0; o < static_cast<int>(run.first_trial_error().rows()); ++o) {
      const std::string name = Name(run.outputs(), o, "output");
      Series first = Line(name + ", trial 0", Times(n, run.sample_time_s()),
                          Row(run.first_trial_error(), o), "", "dot");
      first.group = name;
      Series last = Line(Format("%s, trial %d", name.c_str(), trials - 1),
                         Times(n, run.sample_time_s()), Row(run.last_trial_error(), o));
      last.group = name;
      traces.series.push_back(std::move(first));
      traces.series.push_back(std::move(last));
    }
  } else {
    traces.missing =
        "the run file has no error traces (written by a servotune-sim from before "
        "they were recorded)";
  }
  page->sections.push_back(
      Section{"Learning", "", {}, {std::move(rms), std::move(traces), std::move(parameters)}});
  return Status::Ok();
}

Status BuildIlcPage(const v1::IlcResult& result, const v1::IlcRequest* request, Page* page) {
  page->title = Format("ILC update: %d parameters", result.parameters_size());
  Table params;
  params.title = "theta_{j+1} (5.34-5.36)";
  params.header = {"parameter", "basis", "input", "output", "value", "unit"};
  for (const v1::IlcParameter& p : result.parameters()) {
    params.rows.push_back(
        {p.name(), p.basis(), p.input(), p.output(), Num(p.value(), "%.6g"), p.unit()});
  }
  std::string warnings;
  for (const std::string& w : result.warnings()) warnings += " " + w;
  params.note =
      Format("Convergence condition (5.38): %s (%s); rank %u of the normal matrix.%s",
             Num(result.convergence_value()).c_str(),
             result.monotonic() ? "monotonic" : "NOT monotonic", result.rank(), warnings.c_str());
  Table rms;
  rms.title = "RMS error of trial j and as predicted for trial j+1 (M 5.31)";
  rms.header = {"output", "e_j", "predicted e_{j+1}", "change"};
  for (int o = 0; o < result.error_rms_size(); ++o) {
    const double after =
        o < result.predicted_error_rms_size() ? result.predicted_error_rms(o) : NAN;
    rms.rows.push_back(
        {request ? Name(request->output_names(), o, "output") : Format("output %d", o + 1),
         Num(result.error_rms(o)), Num(after), Percent(after, result.error_rms(o))});
  }
  page->sections.push_back(Section{"Update", "", {std::move(params), std::move(rms)}, {}});

  const double ts = request ? request->sample_time_s() : 0.0;
  Figure traces = TimeFigure("error-traces", "Error e_j and the predicted e_{j+1}",
                             "e" + (request ? Units(request->output_units()) : ""), ts);
  if (Usable(result.predicted_error())) {
    const int n = static_cast<int>(result.predicted_error().cols());
    for (int o = 0; o < static_cast<int>(result.predicted_error().rows()); ++o) {
      const std::string name =
          request ? Name(request->output_names(), o, "output") : Format("output %d", o + 1);
      if (request && Usable(request->error()) && static_cast<int>(request->error().cols()) == n) {
        Series e = Line(name + ", e_j", Times(n, ts), Row(request->error(), o), "", "dot");
        e.group = name;
        traces.series.push_back(std::move(e));
      }
      Series p = Line(name + ", predicted e_{j+1}", Times(n, ts), Row(result.predicted_error(), o));
      p.group = name;
      traces.series.push_back(std::move(p));
    }
    if (!request)
      traces.notes.push_back("e_j needs the request (--request); shown: the prediction.");
  } else {
    traces.missing =
        "the result has no predicted error (a request without an error evaluates "
        "theta only)";
  }
  Figure feedforward = TimeFigure("feedforward", "Feedforward u_ff for trial j+1",
                                  "u_ff" + (request ? Units(request->input_units()) : ""), ts);
  if (Usable(result.feedforward())) {
    const int n = static_cast<int>(result.feedforward().cols());
    for (int i = 0; i < static_cast<int>(result.feedforward().rows()); ++i) {
      feedforward.series.push_back(
          Line(request ? Name(request->input_names(), i, "input") : Format("input %d", i + 1),
               Times(n, ts), Row(result.feedforward(), i)));
    }
  } else {
    feedforward.missing = "the result has no feedforward";
  }
  Figure per_trial;
  per_trial.id = "rms";
  per_trial.title = "RMS error per trial";
  per_trial.missing =
      "one update holds one trial; the RMS and the parameters per trial come from "
      "a run of trials: servotune-sim ilc ... --out run.json, then servotune "
      "report run.json";
  page->sections.push_back(Section{
      "Signals", "", {}, {std::move(traces), std::move(feedforward), std::move(per_trial)}});
  return Status::Ok();
}

}  // namespace servotune::report
