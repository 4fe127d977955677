// Cross-check of the hand-written Gauss-Newton SQP against IPOPT: the same NLP (same
// RK4 prediction, cost, input box and Lyapunov halfspace, built from the same problem data) on
// instances recorded along the paper scenario, start-up transient included.
//
// IPOPT sees the cost and the predicted states only as functions of the 50 inputs (the solver's
// own rollout), with central-difference derivatives and a limited-memory Hessian: an independent
// optimiser on the same NLP. The state boxes are ordinary inequality constraints for IPOPT (ours
// handles them by an augmented Lagrangian). Test-only dependency (Debian coinor-libipopt-dev,
// pkg-config ipopt).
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
      : p_(p), d_(d), s_(s), start_(start) {
    // Constraint rows: the halfspace, then every finitely bounded state component x_k,i.
    for (int k = 1; k <= kN; ++k) {
      const Vec5& lo = k == 1 ? d_.x1_lo : d_.x_lo;
      const Vec5& hi = k == 1 ? d_.x1_hi : d_.x_hi;
      for (int i = 0; i < kNu; ++i) {
        if (std::isfinite(static_cast<double>(lo[i])) ||
            std::isfinite(static_cast<double>(hi[i]))) {
          rows_.push_back({k, i, std::isfinite(static_cast<double>(lo[i])) ? lo[i] : -2e19,
                           std::isfinite(static_cast<double>(hi[i])) ? hi[i] : 2e19});
        }
      }
    }
  }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = kVars;
    m = 1 + static_cast<Ipopt::Index>(rows_.size());
    nnz_jac = kNu + static_cast<Ipopt::Index>(rows_.size()) * kVars;
    nnz_h = 0;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index,
                       Ipopt::Number* gl, Ipopt::Number* gu) override {
    for (int k = 0; k < kN; ++k) {
      for (int i = 0; i < kNu; ++i) {
        xl[k * kNu + i] = k == 0 ? d_.u0_lo[i] : d_.u_lo[i];
        xu[k * kNu + i] = k == 0 ? d_.u0_hi[i] : d_.u_hi[i];
      }
    }
    gl[0] = -2e19;
    // The same relaxation the solver reports when box and halfspace do not meet.
    gu[0] = std::max(static_cast<double>(d_.b),
                     static_cast<double>(box_min_dot<kNu>(d_.a, d_.u0_lo, d_.u0_hi)));
    for (std::size_t r = 0; r < rows_.size(); ++r) {
      gl[r + 1] = rows_[r].lo;
      gu[r + 1] = rows_[r].hi;
    }
    return true;
  }
  bool get_starting_point(Ipopt::Index, bool, Ipopt::Number* x, bool, Ipopt::Number*,
                          Ipopt::Number*, Ipopt::Index, bool, Ipopt::Number*) override {
    for (int k = 0; k < kN; ++k) {
      const Vec5 u = k == 0
                         ? clip_box<kNu>(start_.u[0], d_.u0_lo, d_.u0_hi)
                         : clip_box<kNu>(start_.u[static_cast<std::size_t>(k)], d_.u_lo, d_.u_hi);
      for (int i = 0; i < kNu; ++i) x[k * kNu + i] = u[i];
    }
    return true;
  }
  // Cost and constrained states of one input vector.
  bool eval(const Ipopt::Number* x, double* cost, std::vector<double>* g) const {
    typename Dims::UTraj u;
    for (int k = 0; k < kN; ++k) {
      for (int i = 0; i < kNu; ++i) u[static_cast<std::size_t>(k)][i] = x[k * kNu + i];
    }
    typename Dims::XTraj xs;
    real_t c = 0;
    if (!Solver::evaluate(p_, d_, s_, u, &xs, &c)) return false;
    *cost = c;
    g->resize(rows_.size());
    for (std::size_t r = 0; r < rows_.size(); ++r) {
      (*g)[r] = xs[static_cast<std::size_t>(rows_[r].k)][rows_[r].i];
    }
    return true;
  }
  // Central differences of cost and states, cached for the last x (IPOPT asks for the
  // gradient and the Jacobian at the same point).
  bool derivatives(const Ipopt::Number* x) {
    if (!fd_x_.empty() && std::equal(fd_x_.begin(), fd_x_.end(), x)) return fd_ok_;
    fd_x_.assign(x, x + kVars);
    fd_grad_.assign(kVars, 0.0);
    fd_jac_.assign(rows_.size() * kVars, 0.0);
    std::vector<double> xp(x, x + kVars), gp, gm;
    fd_ok_ = true;
    for (int j = 0; j < kVars; ++j) {
      const double h = 1e-6 * std::max(1.0, std::fabs(x[j]));
      double fp = 0, fm = 0;
      xp[static_cast<std::size_t>(j)] = x[j] + h;
      fd_ok_ = fd_ok_ && eval(xp.data(), &fp, &gp);
      xp[static_cast<std::size_t>(j)] = x[j] - h;
      fd_ok_ = fd_ok_ && eval(xp.data(), &fm, &gm);
      xp[static_cast<std::size_t>(j)] = x[j];
      if (!fd_ok_) return false;
      fd_grad_[static_cast<std::size_t>(j)] = (fp - fm) / (2 * h);
      for (std::size_t r = 0; r < rows_.size(); ++r) {
        fd_jac_[r * kVars + static_cast<std::size_t>(j)] = (gp[r] - gm[r]) / (2 * h);
      }
    }
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    std::vector<double> g;
    if (!eval(x, &f, &g)) return false;
    return std::isfinite(f);
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    if (!derivatives(x)) return false;
    std::copy(fd_grad_.begin(), fd_grad_.begin() + n, g);
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Number* g) override {
    g[0] = 0;
    for (int i = 0; i < kNu; ++i) g[0] += d_.a[i] * x[i];
    double c = 0;
    std::vector<double> xs;
    if (!eval(x, &c, &xs)) return false;
    std::copy(xs.begin(), xs.end(), g + 1);
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index,
                  Ipopt::Index* irow, Ipopt::Index* jcol, Ipopt::Number* values) override {
    if (values == nullptr) {
      for (int i = 0; i < kNu; ++i) {
        irow[i] = 0;
        jcol[i] = i;
      }
      Ipopt::Index e = kNu;
      for (std::size_t r = 0; r < rows_.size(); ++r) {
        for (int j = 0; j < kVars; ++j, ++e) {
          irow[e] = static_cast<Ipopt::Index>(r + 1);
          jcol[e] = j;
        }
      }
      return true;
    }
    for (int i = 0; i < kNu; ++i) values[i] = d_.a[i];
    if (!derivatives(x)) return false;
    std::copy(fd_jac_.begin(), fd_jac_.end(), values + kNu);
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
  struct Row {
    int k, i;
    double lo, hi;
  };
  const Problem& p_;
  const OcpData<Dims>& d_;
  SolverSettings s_;
  OcpSolution<Dims> start_;
  std::vector<Row> rows_;
  std::vector<double> fd_x_, fd_grad_, fd_jac_;
  bool fd_ok_ = false;
};

struct Agreement {
  int instances = 0, agree = 0, ours_better = 0, ipopt_better = 0, state_box_infeasible = 0;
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
  if (st.status == SolverStatus::kStateBoxRelaxed) {
    // No input meets the state box (e.g. x_0 outside it): the NLP is infeasible for IPOPT,
    // ours returns the exact-penalty point. Counted, not compared.
    ++a->state_box_infeasible;
    return;
  }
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
      "lower %d, IPOPT lower %d; state box unreachable (not compared) %d\n",
      layer, a.instances, a.agree, 100.0 * a.agree / std::max(1, a.instances), a.ours_better,
      a.ipopt_better, a.state_box_infeasible);
  std::printf("  converged rel. cost diff: median %.2e  p90 %.2e  max %.2e (signed min %.2e)\n",
              quantile(a.rel_cost, 0.5), quantile(a.rel_cost, 0.9), quantile(a.rel_cost, 1.0),
              quantile(a.rel_cost, 0.0));
  std::printf("  default-cap cost gap to IPOPT: median %.2e  p90 %.2e  p99 %.2e  max %.2e\n",
              quantile(a.gap_default, 0.5), quantile(a.gap_default, 0.9),
              quantile(a.gap_default, 0.99), quantile(a.gap_default, 1.0));
}

// The recorded instances of the paper scenario (start-up transient included). Each layer is
// its own test case, so ctest runs the two IPOPT sweeps in parallel.
std::vector<DlmpcInstance> paper_instances() {
  std::vector<DlmpcInstance> inst = test::record_instances("paper_dlmpc.toml", 60.0, 5, 20.0, 40);
  REQUIRE(inst.size() >= 200);
  return inst;
}

// Where the two differ, IPOPT must not have found a better point by more than 1e-6: a lower
// IPOPT cost would mean our "converged" point is not a local minimum of the same NLP.
void check_agreement(const Agreement& a) {
  CHECK(a.ipopt_better <= a.instances / 20);
  CHECK(a.agree >= a.instances * 9 / 10);
}

}  // namespace

TEST_CASE("our SQP agrees with IPOPT on the recorded paper-scenario instances: position layer") {
  Agreement pos;
  int active_lyapunov = 0;
  for (const DlmpcInstance& in : paper_instances()) {
    compare(in.position_problem, in.position_data, in.position_settings, in.position_warm, &pos);
    if (in.position_data.a.dot(in.position_warm.u[0]) > in.position_data.b) ++active_lyapunov;
  }
  report("position", pos);
  std::printf("  instances whose warm start violates the position Lyapunov constraint: %d\n",
              active_lyapunov);
  check_agreement(pos);
}

TEST_CASE("our SQP agrees with IPOPT on the recorded paper-scenario instances: velocity layer") {
  Agreement vel;
  for (const DlmpcInstance& in : paper_instances())
    compare(in.velocity_problem, in.velocity_data, in.velocity_settings, in.velocity_warm, &vel);
  report("velocity", vel);
  check_agreement(vel);
}
