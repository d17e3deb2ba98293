#include "mimo/check.h"

#include <cmath>

namespace servotune::mimo::internal {

Status CheckShape(const frf::Frf& f, const std::string& name, int min_points) {
  if (f.outputs < 1 || f.inputs < 1)
    return InvalidArgument(name, "size " + std::to_string(f.outputs) + " x " +
                                     std::to_string(f.inputs) + " has no entries");
  if (f.points() < min_points)
    return InvalidArgument(name + ".freq_hz", "has " + std::to_string(f.points()) +
                                                  " points, at least " +
                                                  std::to_string(min_points) + " are needed");
  if (f.values.rows() != f.points() || f.values.cols() != f.outputs * f.inputs)
    return InvalidArgument(name + ".values", "is " + std::to_string(f.values.rows()) + " x " +
                                                 std::to_string(f.values.cols()) + ", expected " +
                                                 std::to_string(f.points()) + " x " +
                                                 std::to_string(f.outputs * f.inputs) +
                                                 " (points x outputs*inputs)");
  return Status::Ok();
}

Status CheckSquare(const frf::Frf& f, const std::string& name, int min_points) {
  if (Status s = CheckShape(f, name, min_points); !s.ok()) return s;
  if (f.outputs != f.inputs)
    return InvalidArgument(name, "is " + std::to_string(f.outputs) + " x " +
                                     std::to_string(f.inputs) + ", a square matrix is needed");
  return Status::Ok();
}

Status CheckSameGrid(const frf::Frf& a, const std::string& a_name, const frf::Frf& b,
                     const std::string& b_name) {
  return frf::SameGrid(a, b, a_name, b_name);
}

Status CheckGrid(const Eigen::ArrayXd& freq_hz, const std::string& name) {
  return frf::ValidateGrid(freq_hz, name);
}

std::string PointField(const std::string& name, int k) {
  return name + ".values[" + std::to_string(k) + "]";
}

std::string AtHz(double freq_hz) { return "at " + Number(freq_hz) + " Hz: "; }

}  // namespace servotune::mimo::internal
