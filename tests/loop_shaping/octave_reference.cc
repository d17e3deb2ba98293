#include "octave_reference.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "servotune/sdk/text.h"

namespace servotune::loop_shaping::testing {
namespace {

// An Octave matrix literal with round-trip precision.
std::string Literal(const Eigen::MatrixXd& m) {
  if (m.size() == 0)
    return "zeros(" + std::to_string(m.rows()) + ", " + std::to_string(m.cols()) + ")";
  std::string s = "[";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) s += Format("%.17g ", m(i, j));
    s += i + 1 < m.rows() ? ";\n" : "";
  }
  return s + "]";
}

std::string System(const std::string& name, const lti::StateSpace& s) {
  return name + " = struct(\"a\", " + Literal(s.A) + ", \"b\", " + Literal(s.B) + ", \"c\", " +
         Literal(s.C) + ", \"d\", " + Literal(s.D) + ");\n";
}

frf::Frf ReadFrf(std::istream& in, const Eigen::ArrayXd& freq_hz, int outputs, int inputs) {
  frf::Frf f(freq_hz, outputs, inputs);
  for (int k = 0; k < f.points(); ++k)
    for (int c = 0; c < outputs * inputs; ++c) {
      double re = 0.0, im = 0.0;
      in >> re >> im;
      f.values(k, c) = {re, im};
    }
  return f;
}

}  // namespace

StatusOr<std::vector<OctaveDesignOutput>> RunOctaveNcfsyn(
    const std::string& dir, const std::vector<OctaveDesignInput>& designs, double factor,
    const Eigen::ArrayXd& freq_hz, int repeats) {
  {
    std::ofstream in(dir + "/inputs.m");
    in << "names = {";
    for (const OctaveDesignInput& d : designs) in << "\"" << d.name << "\" ";
    in << "};\n";
    for (size_t i = 0; i < designs.size(); ++i) {
      in << System("P{" + std::to_string(i + 1) + "}", designs[i].plant);
      in << System("W1{" + std::to_string(i + 1) + "}", designs[i].w1);
      in << System("W2{" + std::to_string(i + 1) + "}", designs[i].w2);
    }
    in << Format("factor = %.17g;\nrepeats = %d;\n", factor, repeats);
    in << "freq_hz = " << Literal(freq_hz.matrix().transpose()) << ";\n";
    if (!in) return Status(StatusCode::kInternal, "cannot write " + dir + "/inputs.m");
  }
  const std::string command = "octave-cli --no-gui --norc -q " + std::string(SERVOTUNE_SOURCE_DIR) +
                              "/tests/loop_shaping/ncfsyn_reference.m " + dir + " > " + dir +
                              "/octave.log 2>&1";
  if (std::system(command.c_str()) != 0) {
    std::ifstream log(dir + "/octave.log");
    std::stringstream text;
    text << log.rdbuf();
    return Status(StatusCode::kUnavailable, "octave-cli failed: " + text.str());
  }
  std::ifstream out(dir + "/outputs.txt");
  if (!out) return Status(StatusCode::kUnavailable, "octave wrote no outputs.txt");
  std::vector<OctaveDesignOutput> results;
  for (size_t i = 0; i < designs.size(); ++i) {
    OctaveDesignOutput r;
    out >> r.gamma_min >> r.gamma_level >> r.gamma_achieved;
    const lti::StateSpace& p = designs[i].plant;
    r.controller = ReadFrf(out, freq_hz, p.inputs(), p.outputs());
    r.shaped_controller = ReadFrf(out, freq_hz, p.inputs(), p.outputs());
    out >> r.ncfsyn_time_s >> r.care_time_s;
    if (!out) return Status(StatusCode::kInternal, "outputs.txt is short");
    results.push_back(std::move(r));
  }
  return results;
}

}  // namespace servotune::loop_shaping::testing
