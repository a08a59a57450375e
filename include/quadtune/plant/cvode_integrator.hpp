#pragma once
#include <string>
// SUNDIALS CVODE (6.4) behind PlantIntegrator. The held input jumps at every control tick, so each
// advance() re-initialises CVODE at t0 and stops exactly at t0 + dt (SUNDIALS' cv_kpr example style).
// Every return code is checked and turned into an exception naming the call.
#include <memory>

#include "quadtune/plant/integrator.hpp"

namespace quadtune {

// The SUNDIALS release compiled in (quadtune --version).
std::string sundials_version();


class CvodeIntegrator final : public PlantIntegrator {
 public:
  CvodeIntegrator(const PlantModel& model, const IntegratorOptions& options);
  ~CvodeIntegrator() override;
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  void advance(PlantState<double>& x, const PlantInput<double>& u, double t0, double dt) override;
  IntegratorStats stats() const override;
  void set_motor_efficiency(const Eigen::Vector4d& eta) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace quadtune
