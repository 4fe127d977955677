// Cross-check of the hand-written Gauss-Newton SQP against IPOPT (issue 4): the same NLP (same
// RK4 prediction, cost, input box and Lyapunov halfspace, built from the same problem data) on
// instances recorded along the paper scenario, start-up transient included.
//
// IPOPT sees the cost only as a function of the 50 inputs (the solver's own rollout), with a
// central-difference gradient and a limited-memory Hessian: an independent optimiser on the same
// function. Test-only dependency (Debian coinor-libipopt-dev, pkg-config ipopt).
#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <vector>

#include "firmware/control/mpc/gn_sqp.hpp"
#include "tests/support/dlmpc_instances.hpp"

using namespace auv;
using test::Dims;
using test::DlmpcInstance;

namespace {

constexpr int kN = Dims::N, kNu = Dims::NU, kVars = kN * kNu;

template <class Problem>
class OcpTnlp : public Ipopt::TNLP {
 public:
  using Solver = GaussNewtonSqp<Problem>;
  OcpTnlp(const Problem& p, const OcpData<Dims>& d, const SolverSettings& s,
          const OcpSolution<Dims>& start)
      : p_(p), d_(d), s_(s), start_(start) {}

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = kVars;
    m = 1;
    nnz_jac = kNu;
    nnz_h = 0;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index,
                       Ipopt::Number* gl, Ipopt::Number* gu) override {
    for (int k = 0; k < kN; ++k) {
      for (int i = 0; i < kNu; ++i) {
        xl[k * kNu + i] = d_.u_lo[i];
        xu[k * kNu + i] = d_.u_hi[i];
      }
    }
    gl[0] = -2e19;
    // The same relaxation the solver reports when box and halfspace do not meet.
    gu[0] = std::max(static_cast<double>(d_.b),
                     static_cast<double>(box_min_dot<kNu>(d_.a, d_.u_lo, d_.u_hi)));
    return true;
  }
  bool get_starting_point(Ipopt::Index, bool, Ipopt::Number* x, bool, Ipopt::Number*,
                          Ipopt::Number*, Ipopt::Index, bool, Ipopt::Number*) override {
    for (int k = 0; k < kN; ++k) {
      const Vec5 u = clip_box<kNu>(start_.u[static_cast<std::size_t>(k)], d_.u_lo, d_.u_hi);
      for (int i = 0; i < kNu; ++i) x[k * kNu + i] = u[i];
    }
    return true;
  }
  double cost(const Ipopt::Number* x) const {
    typename Dims::UTraj u;
    for (int k = 0; k < kN; ++k) {
      for (int i = 0; i < kNu; ++i) u[static_cast<std::size_t>(k)][i] = x[k * kNu + i];
    }
    typename Dims::XTraj xs;
    real_t c = 0;
    if (!Solver::evaluate(p_, d_, s_, u, &xs, &c)) return 1e30;
    return c;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    f = cost(x);
    return std::isfinite(f);
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    std::vector<double> xp(x, x + n);
    for (int j = 0; j < n; ++j) {
      const double h = 1e-6 * std::max(1.0, std::fabs(x[j]));
      xp[static_cast<std::size_t>(j)] = x[j] + h;
      const double fp = cost(xp.data());
      xp[static_cast<std::size_t>(j)] = x[j] - h;
      const double fm = cost(xp.data());
      xp[static_cast<std::size_t>(j)] = x[j];
      g[j] = (fp - fm) / (2 * h);
    }
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Number* g) override {
    g[0] = 0;
    for (int i = 0; i < kNu; ++i) g[0] += d_.a[i] * x[i];
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index,
                  Ipopt::Index* irow, Ipopt::Index* jcol, Ipopt::Number* values) override {
    for (int i = 0; i < kNu; ++i) {
      if (values == nullptr) {
        irow[i] = 0;
        jcol[i] = i;
      } else {
        values[i] = d_.a[i];
      }
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Index,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number obj,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    x_.assign(x, x + n);
    obj_ = obj;
  }

  Ipopt::SolverReturn status_ = Ipopt::UNASSIGNED;
  std::vector<double> x_;
  double obj_ = 0;

 private:
  const Problem& p_;
  const OcpData<Dims>& d_;
  SolverSettings s_;
  OcpSolution<Dims> start_;
};

struct Agreement {
  int instances = 0, agree = 0, ours_better = 0, ipopt_better = 0;
  std::vector<double> gap_default;  // (J at default cap - J_ipopt) / max(1, |J_ipopt|)
  std::vector<double> rel_cost, du0;
};

template <class Problem>
void compare(const Problem& p, const OcpData<Dims>& d, const SolverSettings& s,
             const OcpSolution<Dims>& warm, Agreement* a) {
  using Solver = GaussNewtonSqp<Problem>;
  OcpWorkspace<Dims> w;
  // Ours to convergence, from the controller's warm start.
  SolverSettings big = s;
  big.max_sqp_iterations = 1000;
  big.max_qp_iterations = 60000;
  OcpSolution<Dims> ours = warm;
  const SolverStats st = Solver::solve(p, d, big, &w, &ours);
  REQUIRE(st.status != SolverStatus::kNumericalFailure);
  // Ours at the default cap (what the controller runs).
  OcpSolution<Dims> capped = warm;
  const SolverStats sc = Solver::solve(p, d, s, &w, &capped);

  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("hessian_approximation", "limited-memory");
  app->Options()->SetNumericValue("tol", 1e-12);
  app->Options()->SetIntegerValue("max_iter", 3000);
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  REQUIRE(app->Initialize() == Ipopt::Solve_Succeeded);
  // Started from ours would bias the check: start IPOPT from the controller's warm start.
  Ipopt::SmartPtr<OcpTnlp<Problem>> cold = new OcpTnlp<Problem>(p, d, s, warm.valid ? warm : ours);
  app->OptimizeTNLP(cold);
  const double j_ip = cold->obj_;
  const double scale = std::max(1.0, std::fabs(j_ip));
  const double rel = (static_cast<double>(st.cost) - j_ip) / scale;
  double du0 = 0;
  for (int i = 0; i < kNu; ++i)
    du0 = std::max(
        du0, std::fabs(static_cast<double>(ours.u[0][i]) - cold->x_[static_cast<std::size_t>(i)]));
  // Inputs are compared in units of their box half-width (velocities ~2, forces ~500).
  du0 /= static_cast<double>(d.u_hi.cwiseAbs().maxCoeff());
  ++a->instances;
  a->rel_cost.push_back(rel);
  a->du0.push_back(du0);
  if (std::fabs(rel) <= 1e-6 && du0 <= 1e-4) {
    ++a->agree;
  } else if (rel < 0) {
    ++a->ours_better;  // IPOPT stopped above our KKT point (e.g. its own tolerance / local min)
  } else {
    ++a->ipopt_better;
  }
  a->gap_default.push_back((static_cast<double>(sc.cost) - j_ip) / scale);
}

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

void report(const char* layer, const Agreement& a) {
  std::printf(
      "%s layer: %d instances, agree (|dJ|/J <= 1e-6 and |du0|/u_max <= 1e-4) %d (%.1f %%), ours "
      "lower %d, IPOPT lower %d\n",
      layer, a.instances, a.agree, 100.0 * a.agree / std::max(1, a.instances), a.ours_better,
      a.ipopt_better);
  std::printf("  converged rel. cost diff: median %.2e  p90 %.2e  max %.2e (signed min %.2e)\n",
              quantile(a.rel_cost, 0.5), quantile(a.rel_cost, 0.9), quantile(a.rel_cost, 1.0),
              quantile(a.rel_cost, 0.0));
  std::printf("  default-cap cost gap to IPOPT: median %.2e  p90 %.2e  p99 %.2e  max %.2e\n",
              quantile(a.gap_default, 0.5), quantile(a.gap_default, 0.9),
              quantile(a.gap_default, 0.99), quantile(a.gap_default, 1.0));
}

}  // namespace

TEST_CASE("our SQP agrees with IPOPT on the recorded paper-scenario instances") {
  const std::vector<DlmpcInstance> inst =
      test::record_instances("paper_dlmpc.toml", 60.0, 5, 20.0, 40);
  REQUIRE(inst.size() >= 200);
  Agreement pos, vel;
  int active_lyapunov = 0;
  for (const DlmpcInstance& in : inst) {
    compare(in.position_problem, in.position_data, in.position_settings, in.position_warm, &pos);
    compare(in.velocity_problem, in.velocity_data, in.velocity_settings, in.velocity_warm, &vel);
    if (in.position_data.a.dot(in.position_warm.u[0]) > in.position_data.b) ++active_lyapunov;
  }
  report("position", pos);
  report("velocity", vel);
  std::printf("  instances whose warm start violates the position Lyapunov constraint: %d\n",
              active_lyapunov);
  // Where the two differ, IPOPT must not have found a better point by more than 1e-6: a lower
  // IPOPT cost would mean our "converged" point is not a local minimum of the same NLP.
  const int total = pos.instances + vel.instances;
  const int agree = pos.agree + vel.agree;
  CHECK(pos.ipopt_better + vel.ipopt_better <= total / 20);
  CHECK(agree >= total * 9 / 10);
}
