#include "servotune/sdk/mimo/closed_loop.h"

#include "mimo/check.h"

namespace servotune::mimo {

namespace {

constexpr double kSingularRcond = 1e-14;

frf::Frf Like(const frf::Frf& grid, int outputs, int inputs, std::string name) {
  frf::Frf f(grid.freq_hz, outputs, inputs);
  f.sample_time_s = grid.sample_time_s;
  f.name = std::move(name);
  return f;
}

}  // namespace

StatusOr<frf::Frf> Sensitivity(const frf::Frf& loop) {
  if (Status s = internal::CheckSquare(loop, "loop"); !s.ok()) return s;
  const int n = loop.outputs;
  frf::Frf s = Like(loop, n, n, "sensitivity");
  s.output_names = loop.output_names;
  s.input_names = loop.output_names;
  const Eigen::MatrixXcd identity = Eigen::MatrixXcd::Identity(n, n);
  for (int k = 0; k < loop.points(); ++k) {
    Eigen::PartialPivLU<Eigen::MatrixXcd> lu(identity + loop.at(k));
    if (!(lu.rcond() > kSingularRcond))
      return InvalidArgument(internal::PointField("loop", k),
                             internal::AtHz(loop.freq_hz[k]) +
                                 "I + L is singular (reciprocal condition number " +
                                 Number(lu.rcond()) + "): a closed-loop pole on the grid");
    s.set(k, lu.inverse());
  }
  return s;
}

StatusOr<frf::Frf> ComplementarySensitivity(const frf::Frf& loop) {
  auto s = Sensitivity(loop);
  if (!s.ok()) return s;
  frf::Frf t = std::move(s).value();
  t.name = "complementary_sensitivity";
  t.values = -t.values;
  for (int i = 0; i < t.outputs; ++i) t.entry(i, i) += 1.0;  // T = I - S
  return t;
}

StatusOr<frf::Frf> LoopGain(const frf::Frf& plant, const frf::Frf& controller) {
  if (Status s = internal::CheckShape(plant, "plant"); !s.ok()) return s;
  if (Status s = internal::CheckShape(controller, "controller"); !s.ok()) return s;
  if (controller.outputs != plant.inputs || controller.inputs != plant.outputs)
    return InvalidArgument("controller", "is " + std::to_string(controller.outputs) + " x " +
                                             std::to_string(controller.inputs) + ", expected " +
                                             std::to_string(plant.inputs) + " x " +
                                             std::to_string(plant.outputs) +
                                             " (plant inputs x plant outputs)");
  if (Status s = internal::CheckSameGrid(plant, "plant", controller, "controller"); !s.ok())
    return s;
  auto loop = frf::Multiply(plant, controller);
  if (loop.ok()) loop->name = "loop";
  return loop;
}

StatusOr<ClosedLoop> CloseLoop(const frf::Frf& plant, const frf::Frf& controller) {
  auto loop = LoopGain(plant, controller);
  if (!loop.ok()) return loop.status();
  auto s = Sensitivity(*loop);
  if (!s.ok()) return s.status();
  ClosedLoop cl;
  cl.loop = std::move(loop).value();
  cl.sensitivity = std::move(s).value();
  cl.complementary = cl.sensitivity;
  cl.complementary.name = "complementary_sensitivity";
  cl.complementary.values = -cl.complementary.values;
  for (int i = 0; i < plant.outputs; ++i) cl.complementary.entry(i, i) += 1.0;  // T = I - S
  cl.process_sensitivity = Like(plant, plant.outputs, plant.inputs, "process_sensitivity");
  cl.control_sensitivity = Like(plant, plant.inputs, plant.outputs, "control_sensitivity");
  for (int k = 0; k < plant.points(); ++k) {
    const Eigen::MatrixXcd sk = cl.sensitivity.at(k);
    cl.process_sensitivity.set(k, sk * plant.at(k));
    cl.control_sensitivity.set(k, controller.at(k) * sk);
  }
  return cl;
}

}  // namespace servotune::mimo
