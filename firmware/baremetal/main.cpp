// Bare-metal self-test image for the Cortex-M7: the real controller core, configured with the
// built-in paper parameters for AUV 1, closes the loop around the nominal model (integrated
// here with RK4 at 100 Hz) for 60 s of simulated time. Exit code 0 if the vehicle reaches its
// formation slot; the final error is printed over semihosting. Its link map is also the proof
// that the core pulls in no allocator (see check_symbols.cmake).
#include <cstdint>

#include "firmware/baremetal/semihosting.hpp"
#include "firmware/control/formation_controller.hpp"
#include "firmware/control/paper_config.hpp"
#include "firmware/core/math.hpp"
#include "firmware/model/auv_model.hpp"
#include "firmware/reference/helix.hpp"

namespace {

auv::FormationController g_controller;  // static storage: the caller owns the memory

struct State {
  auv::Vec5 eta;
  auv::Vec5 nu;
};

State derivative(const auv::Model& m, const State& x, const auv::Vec5& tau) {
  return State{auv::kinematics_J(x.eta) * x.nu, m.nu_dot(x.eta, x.nu, tau)};
}

void rk4(const auv::Model& m, State* x, const auv::Vec5& tau, auv::real_t dt) {
  const auv::real_t half = dt / auv::R(2);
  const State k1 = derivative(m, *x, tau);
  const State k2 = derivative(m, State{x->eta + half * k1.eta, x->nu + half * k1.nu}, tau);
  const State k3 = derivative(m, State{x->eta + half * k2.eta, x->nu + half * k2.nu}, tau);
  const State k4 = derivative(m, State{x->eta + dt * k3.eta, x->nu + dt * k3.nu}, tau);
  x->eta += dt / auv::R(6) * (k1.eta + auv::R(2) * k2.eta + auv::R(2) * k3.eta + k4.eta);
  x->nu += dt / auv::R(6) * (k1.nu + auv::R(2) * k2.nu + auv::R(2) * k3.nu + k4.nu);
}

}  // namespace

extern "C" int firmware_main() {
  using namespace auv;
  ControllerConfig cfg;
  if (paper_controller_config(0, &cfg) != Status::kOk) return 2;
  if (g_controller.configure(cfg) != Status::kOk) return 3;
  const Model plant = nominal_model(cfg.nominal);
  State x{paper_initial_pose(0), Vec5::Zero()};

  constexpr std::uint32_t kSteps = 600;  // 60 s at h = 0.1 s
  ControlOutput out;
  for (std::uint32_t k = 0; k < kSteps; ++k) {
    const time_us t = static_cast<time_us>(k) * cfg.control_period;
    NavSolution nav;
    nav.stamp = t;
    nav.eta = x.eta;
    nav.eta[kPsi] = wrap_angle(nav.eta[kPsi]);
    nav.nu = x.nu;
    if (g_controller.on_nav(nav) != Status::kOk) return 4;
    if (g_controller.step(t, &out) != Status::kOk) return 5;
    g_controller.on_applied_force(out.command.tau);
    for (int j = 0; j < 10; ++j) rk4(plant, &x, out.command.tau, R(0.01));
  }
  const ReferenceSample r = helix_reference(cfg.reference, seconds(kSteps * cfg.control_period));
  const Vec5 e = pose_error(x.eta, r.eta + cfg.offset);
  const real_t err_mm = e.head<3>().norm() * R(1000);
  char buf[16];
  baremetal::semihost_print("auv baremetal self-test: AUV1 position error after 60 s = ");
  baremetal::semihost_print(baremetal::format_uint(static_cast<std::uint32_t>(err_mm), buf));
  baremetal::semihost_print(" mm\n");
  return err_mm < R(200) ? 0 : 1;
}
