#include "modal_plant.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "servotune/sdk/text.h"

namespace servotune::loop_shaping {
namespace {

std::string Index(const std::string& field, int i) { return field + "[" + std::to_string(i) + "]"; }

StatusOr<Eigen::VectorXd> ReadVector(const google::protobuf::RepeatedField<double>& v,
                                     const std::string& field) {
  Eigen::VectorXd out(v.size());
  for (int i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i]))
      return InvalidArgument(Index(field, i), Format("%g is not finite", v[i]));
    out[i] = v[i];
  }
  return out;
}

}  // namespace

double Mode::omega_hz() const { return omega_rad_s / (2.0 * std::numbers::pi); }

Eigen::MatrixXd ModalPlant::RigidBodyResidue() const {
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(n, n);
  for (const Mode& m : rigid) sum += m.Residue();
  return sum;
}

Eigen::MatrixXd ModalPlant::FlexibleStaticGain(int first, int count) const {
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(n, n);
  const int end = std::min(static_cast<int>(flexible.size()), first + count);
  for (int i = first; i < end; ++i)
    sum += flexible[i].Residue() / (flexible[i].omega_rad_s * flexible[i].omega_rad_s);
  return sum;
}

lti::StateSpace ModalPlant::Realisation() const {
  const int modes = static_cast<int>(rigid.size() + flexible.size());
  lti::StateSpace s;
  s.A = Eigen::MatrixXd::Zero(2 * modes, 2 * modes);
  s.B = Eigen::MatrixXd::Zero(2 * modes, n);
  s.C = Eigen::MatrixXd::Zero(n, 2 * modes);
  s.D = Eigen::MatrixXd::Zero(n, n);
  int k = 0;
  for (const Mode& m : rigid) {  // q'' = b^T u, y = c q
    s.A(k, k + 1) = 1.0;
    s.B.row(k + 1) = m.b.transpose();
    s.C.col(k) = m.c;
    k += 2;
  }
  for (const Mode& m : flexible) {  // (3) in energy coordinates [w q, q']
    const double w = m.omega_rad_s;
    s.A(k, k + 1) = w;
    s.A(k + 1, k) = -w;
    s.A(k + 1, k + 1) = -2.0 * m.zeta * w;
    s.B.row(k + 1) = m.b.transpose();
    s.C.col(k) = m.c / w;
    k += 2;
  }
  return s;
}

StatusOr<ModalPlant> ReadModalPlant(const google::protobuf::RepeatedPtrField<v1::IlcSimMode>& modes,
                                    const std::string& field) {
  if (modes.empty()) return InvalidArgument(field, "no modes: the plant is empty");
  ModalPlant plant;
  plant.n = modes[0].b_size();
  for (int i = 0; i < modes.size(); ++i) {
    const v1::IlcSimMode& p = modes[i];
    const std::string at = Index(field, i);
    if (p.b_size() == 0) return InvalidArgument(at + ".b", "is empty");
    if (p.b_size() != plant.n)
      return InvalidArgument(at + ".b",
                             Format("has %d inputs, mode 0 has %d", p.b_size(), plant.n));
    if (p.c_size() != p.b_size())
      return InvalidArgument(
          at + ".c", Format("has %d outputs against %d inputs: the plant must be square (Def. 8: "
                            "as many inputs and outputs as rigid-body degrees of freedom)",
                            p.c_size(), p.b_size()));
    if (!std::isfinite(p.omega_hz()) || p.omega_hz() < 0.0)
      return InvalidArgument(at + ".omega_hz", Format("%g is not a frequency >= 0", p.omega_hz()));
    Mode m;
    m.omega_rad_s = 2.0 * std::numbers::pi * p.omega_hz();
    m.zeta = p.zeta();
    m.request_index = i;
    StatusOr<Eigen::VectorXd> b = ReadVector(p.b(), at + ".b"), c = ReadVector(p.c(), at + ".c");
    if (!b.ok()) return b.status();
    if (!c.ok()) return c.status();
    m.b = *b;
    m.c = *c;
    if (m.omega_rad_s == 0.0) {
      plant.rigid.push_back(m);
    } else {
      if (!std::isfinite(m.zeta) || m.zeta <= 0.0)
        return InvalidArgument(at + ".zeta",
                               Format("%g: a flexible mode needs a damping zeta > 0", m.zeta));
      plant.flexible.push_back(m);
    }
  }
  if (plant.rigid.empty())
    return InvalidArgument(field,
                           "no rigid-body mode (omega_hz = 0): Procedure 13 decouples the "
                           "plant by its rigid-body part (Prop. 9)");
  if (plant.flexible.empty())
    return InvalidArgument(field, "no flexible mode (omega_hz > 0): there is no resonance to damp");
  std::stable_sort(plant.flexible.begin(), plant.flexible.end(),
                   [](const Mode& a, const Mode& b) { return a.omega_rad_s < b.omega_rad_s; });
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(plant.RigidBodyResidue());
  const Eigen::VectorXd s = svd.singularValues();
  const int rank = static_cast<int>((s.array() > 1e-10 * s[0]).count());
  if (!(s[0] > 0.0) || rank < plant.n)
    return InvalidArgument(
        field, Format("the rigid-body modes give P_rb = sum c b^T / s^2 of rank %d < n = %d: "
                      "every input and output direction needs a rigid-body mode (Prop. 9)",
                      s[0] > 0.0 ? rank : 0, plant.n));
  return plant;
}

}  // namespace servotune::loop_shaping
