// The mode_shape page (Hoogendijk et al. 2014): the characteristic loci of L = T_y H T_u C before
// and after the directional notches T_i N_i T_i^-1 (H 16 / 20) with the radius-0.5 circle around
// -1 (H §4.2), the columns of H T_in,i around each mode (the mode in the first, the others
// cleared: H 21-22), and the notches' Bode plots. The loci need the request (the plant and the
// controller); the notches and mode shapes come from the result.
#include <cmath>

#include "builders.h"
#include "figures.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/mimo/loci.h"
#include "servotune/sdk/text.h"

namespace servotune::report {
namespace {

Eigen::MatrixXd Matrix(const v1::RealMatrix& m, int identity_size) {
  if (m.rows() == 0 && m.cols() == 0)
    return Eigen::MatrixXd::Identity(identity_size, identity_size);
  Eigen::MatrixXd out(m.rows(), m.cols());
  for (int r = 0; r < static_cast<int>(m.rows()); ++r)
    for (int c = 0; c < static_cast<int>(m.cols()); ++c) out(r, c) = m.data(r * m.cols() + c);
  return out;
}

std::string List(const google::protobuf::RepeatedField<double>& v, const char* format = "%.3g") {
  std::string s;
  for (double x : v) {
    if (!s.empty()) s += ", ";
    s += Num(x, format);
  }
  return "[" + s + "]";
}

Table ModesTable(const v1::ModeShapeResult& result) {
  Table t;
  t.title = Format(
      "Modes and notches (%s side; GA seed %llu, population %u, %u generations, "
      "refinement %s)",
      result.side().c_str(), static_cast<unsigned long long>(result.seed()), result.population(),
      result.generations(), result.refinement().c_str());
  t.header = {"mode",   "f [Hz]",      "target [Hz]",        "angles [deg]", "mode shape",
              "J (22)", "J best axis", "notch zeta num/den", "depth [dB]",   "other columns [dB]"};
  for (int i = 0; i < result.modes_size(); ++i) {
    const v1::ModeShapeMode& m = result.modes(i);
    t.rows.push_back(
        {std::to_string(i + 1), Num(m.frequency_hz()), Num(m.target_frequency_hz()),
         List(m.angles_deg(), "%.4g"), List(m.mode_shape()), Num(m.cost()),
         Num(m.cost_axis_aligned()) + " (axis " + std::to_string(m.best_axis() + 1) + ")",
         Num(m.notch().zeta_num(), "%.3g") + " / " + Num(m.notch().zeta_den(), "%.3g"),
         Num(m.notch().depth_db(), "%.3g"), Num(m.other_columns_db(), "%.3g")});
  }
  return t;
}

Table LociTable(const v1::ModeShapeResult& result) {
  Table t;
  t.title = Format("min |1 + lambda_i(L)| over the grid against the circle radius %.3g",
                   result.circle_radius());
  t.header = {"loop", "distance", "at [Hz]", "notch states"};
  t.rows = {
      {"no notches", Num(result.loci_distance_before()), Num(result.loci_distance_before_hz()),
       "0"},
      {"directional notches", Num(result.loci_distance_after()),
       Num(result.loci_distance_after_hz()), std::to_string(result.notch_order_directional())},
      {"one notch per loop per mode", Num(result.loci_distance_conventional()),
       Num(result.loci_distance_conventional_hz()),
       std::to_string(result.notch_order_conventional())}};
  return t;
}

// The loop pieces of the request, per grid point.
struct Loop {
  Eigen::ArrayXd freq;
  std::vector<Eigen::MatrixXcd> h, c;
  Eigen::MatrixXd t_u, t_y;
  bool input_side = true;
};

StatusOr<Loop> ReadLoop(const v1::ModeShapeRequest& request) {
  StatusOr<frf::Frf> plant = frf::FromProto(request.plant());
  if (!plant.ok()) return plant.status().WithFieldPrefix("--request.plant");
  StatusOr<frf::Frf> controller = frf::FromProto(request.controller());
  if (!controller.ok()) return controller.status().WithFieldPrefix("--request.controller");
  if (Status s = frf::SameGrid(*plant, *controller, "plant", "controller"); !s.ok())
    return s.WithFieldPrefix("--request");
  Loop loop;
  loop.freq = plant->freq_hz;
  loop.t_u = Matrix(request.t_u(), plant->inputs);
  loop.t_y = Matrix(request.t_y(), plant->outputs);
  loop.input_side = request.side() == v1::ModeShapeRequest::INPUT;
  if (loop.t_u.rows() != plant->inputs || loop.t_y.cols() != plant->outputs ||
      loop.t_y.rows() != loop.t_u.cols() || controller->outputs != loop.t_u.cols() ||
      controller->inputs != loop.t_y.rows()) {
    return InvalidArgument("--request", "the sizes of plant, t_u, t_y and controller disagree");
  }
  for (int k = 0; k < plant->points(); ++k) {
    loop.h.push_back(plant->at(k));
    loop.c.push_back(controller->at(k));
  }
  return loop;
}

// Adds the loci of `loop` as one series per locus.
Status AddLoci(const frf::Frf& loop, const std::string& name, const std::string& color,
               const std::string& dash, bool visible, Figure* fig) {
  StatusOr<mimo::CharacteristicLoci> loci = mimo::TrackCharacteristicLoci(loop);
  if (!loci.ok()) return loci.status();
  for (Eigen::Index i = 0; i < loci->eigenvalues.cols(); ++i) {
    Series s = NyquistCurve(Format("%s, locus %d", name.c_str(), static_cast<int>(i + 1)),
                            loci->freq_hz, loci->eigenvalues.col(i), color, dash);
    s.group = name;
    s.visible = visible;
    fig->series.push_back(std::move(s));
  }
  return Status::Ok();
}

}  // namespace

Status BuildModeShapePage(const v1::ModeShapeResult& result, const v1::ModeShapeRequest* request,
                          Page* page) {
  page->title = Format("Directional notch filters: %d mode%s", result.modes_size(),
                       result.modes_size() == 1 ? "" : "s");
  page->sections.push_back(Section{"Design", "", {LociTable(result), ModesTable(result)}, {}});

  Figure loci_fig = NyquistFigure("loci", Format("Characteristic loci of L before and after the "
                                                 "directional notches, circle of radius %.3g "
                                                 "around -1 (H §4.2)",
                                                 result.circle_radius()));
  Figure notches = BodeFigure("notches-bode", "The notches N_i (H 14), as implemented");
  std::vector<frf::Frf> notch_frf;
  for (int i = 0; i < result.modes_size(); ++i) {
    StatusOr<frf::Frf> n = frf::FromProto(result.modes(i).notch().filter().frf());
    if (!n.ok()) return n.status().WithFieldPrefix(Format("result.modes[%d].notch.filter.frf", i));
    AddBode(&notches, Format("N_%d at %.4g Hz", i + 1, result.modes(i).frequency_hz()), n->freq_hz,
            n->entry(0, 0));
    notch_frf.push_back(std::move(*n));
  }
  std::vector<Figure> columns;
  if (request == nullptr) {
    loci_fig.missing = NeedsRequest("the plant H and the controller C");
  } else {
    StatusOr<Loop> loop = ReadLoop(*request);
    if (!loop.ok()) return loop.status();
    const int K = static_cast<int>(loop->freq.size());
    const int r = static_cast<int>(loop->t_u.cols());
    for (const frf::Frf& n : notch_frf) {
      if (n.points() != K) return InvalidArgument("result.modes.notch", "not on the request grid");
    }
    frf::Frf before(loop->freq, r, r), after(loop->freq, r, r), conventional(loop->freq, r, r);
    for (int k = 0; k < K; ++k) {
      const Eigen::MatrixXcd decoupled = loop->t_y * loop->h[k] * loop->t_u;  // H_d (10)
      before.set(k, decoupled * loop->c[k]);
      // D = prod_i (I + (N_i - 1) d_i d_i^T) = prod_i T_i diag(N_i, 1, ..., 1) T_i^-1 (H 16 / 20).
      const int nd = loop->input_side ? static_cast<int>(loop->h[k].cols())
                                      : static_cast<int>(loop->h[k].rows());
      Eigen::MatrixXcd d = Eigen::MatrixXcd::Identity(nd, nd);
      for (int i = 0; i < result.modes_size(); ++i) {
        const auto& shape = result.modes(i).mode_shape();
        if (shape.size() != nd) return InvalidArgument("result.modes.mode_shape", "wrong length");
        const Eigen::VectorXd b = Eigen::Map<const Eigen::VectorXd>(shape.data(), nd);
        d = d * (Eigen::MatrixXcd::Identity(nd, nd) +
                 (notch_frf[i].values(k, 0) - 1.0) * (b * b.transpose()).cast<Complex>());
      }
      after.set(k, loop->input_side
                       ? Eigen::MatrixXcd(loop->t_y * loop->h[k] * d * loop->t_u * loop->c[k])
                       : Eigen::MatrixXcd(loop->t_y * d * loop->h[k] * loop->t_u * loop->c[k]));
      Eigen::VectorXcd channel = Eigen::VectorXcd::Ones(r);
      for (const v1::ConventionalNotch& cn : result.conventional_notches()) {
        StatusOr<frf::Frf> n = frf::FromProto(cn.notch().filter().frf());
        if (!n.ok() || n->points() != K || static_cast<int>(cn.loop()) >= r) continue;
        channel(cn.loop()) *= n->values(k, 0);
      }
      conventional.set(k, decoupled * channel.asDiagonal() * loop->c[k]);
    }
    if (Status s = AddLoci(before, "no notches", "#7f7f7f", "dash", true, &loci_fig); !s.ok())
      return s;
    if (Status s = AddLoci(after, "directional notches", "#1f77b4", "solid", true, &loci_fig);
        !s.ok())
      return s;
    if (Status s = AddLoci(conventional, "one notch per loop per mode", "#ff7f0e", "dot", false,
                           &loci_fig);
        !s.ok())
      return s;
    loci_fig.series.push_back(Circle(Format("circle |1 + lambda| = %.3g", result.circle_radius()),
                                     {-1.0, 0.0}, result.circle_radius(), "#d62728"));
    loci_fig.notes.push_back(
        "Click 'one notch per loop per mode' in the legend for the "
        "conventional design's loci (H §5.2).");

    // |H T_in,i| (input side) or |T_out,i H| (output side) around each mode.
    for (int i = 0; i < result.modes_size(); ++i) {
      const v1::ModeShapeMode& m = result.modes(i);
      const Eigen::MatrixXd t = Matrix(m.transformation(), 0);
      const bool input = loop->input_side;
      Figure fig = SpectrumFigure(
          Format("columns-mode%d", i + 1),
          Format("Mode %d at %.4g Hz: %s of %s around the mode (H 21-22)", i + 1, m.frequency_hz(),
                 input ? "columns" : "rows", input ? "H T_in" : "T_out H"),
          input ? "|column| (2-norm)" : "|row| (2-norm)");
      std::vector<int> window;
      for (int k = 0; k < K; ++k) {
        if (loop->freq[k] >= m.frequency_hz() / 1.6 && loop->freq[k] <= m.frequency_hz() * 1.6)
          window.push_back(k);
      }
      const int count = static_cast<int>(input ? t.cols() : t.rows());
      for (int j = 0; j < count; ++j) {
        std::vector<double> x, y, raw;
        for (int k : window) {
          const Eigen::MatrixXcd h = loop->h[k];
          const Eigen::MatrixXcd mk = input ? Eigen::MatrixXcd(h * t) : Eigen::MatrixXcd(t * h);
          x.push_back(loop->freq[k]);
          y.push_back(input ? mk.col(j).norm() : mk.row(j).norm());
          raw.push_back(input ? h.col(j).norm() : h.row(j).norm());
        }
        Series s = Line(Format("%d%s", j + 1, j == 0 ? " (along the mode shape)" : ""), x, y);
        s.group = Format("%d", j + 1);
        fig.series.push_back(std::move(s));
        Series plain = Line(Format("%d of %s", j + 1, input ? "H" : "H (row)"), x, raw, "", "dot");
        plain.group = Format("%d", j + 1);
        plain.visible = false;
        fig.series.push_back(std::move(plain));
      }
      for (double hz : m.line_frequencies_hz()) fig.lines.push_back({true, hz, "", "#ccc", 0});
      fig.notes.push_back(
          "Vertical lines: the grid lines the cost J sums over. Dotted (click "
          "in the legend): the same of H itself, before the transformation.");
      columns.push_back(std::move(fig));
    }
  }
  Section loci_section{"Characteristic loci", "", {}, {}};
  loci_section.figures.push_back(std::move(loci_fig));
  page->sections.push_back(std::move(loci_section));
  Section modes_section{"Mode shapes", "", {}, {}};
  for (Figure& f : columns) modes_section.figures.push_back(std::move(f));
  if (request == nullptr) {
    Figure f;
    f.id = "columns";
    f.title = "Columns of H T_in around each mode";
    f.missing = NeedsRequest("the plant H");
    modes_section.figures.push_back(std::move(f));
  }
  page->sections.push_back(std::move(modes_section));
  page->sections.push_back(Section{"Notches", "", {}, {std::move(notches)}});
  return Status::Ok();
}

}  // namespace servotune::report
