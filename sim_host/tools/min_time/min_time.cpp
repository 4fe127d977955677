#include "sim_host/tools/min_time/min_time.hpp"

#include <IpIpoptApplication.hpp>
#include <IpIpoptData.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "firmware/core/math.hpp"
#include "firmware/reference/path.hpp"
#include "sim_host/runner/sil_runner.hpp"

namespace auv::sim {
namespace {

constexpr int kX = 10;  // state: eta (5), nu (5)
constexpr int kU = 5;   // force
constexpr int kBand = 3;

using Vec10 = Eigen::Matrix<double, kX, 1>;

Vec10 pack(const PlantState& s) {
  Vec10 v;
  v << s.eta, s.nu;
  return v;
}
PlantState unpack(const Vec10& v) {
  PlantState s;
  s.eta = v.head<5>();
  s.nu = v.tail<5>();
  return s;
}

// The slot eta_ir(t) = eta_r(t) + d_ir and its rate.
struct Slot {
  ReferencePath ref;
  Vec5d offset;
  void at(double t, Vec5d* eta, Vec5d* rate) const {
    const ReferenceSample r = reference_at(ref, static_cast<real_t>(t));
    *eta = r.eta.cast<double>() + offset;
    *rate = r.eta_dot.cast<double>();
  }
};

// The true plant with sign(nu) of the bias term replaced by tanh(nu / eps).
class SmoothPlant {
 public:
  SmoothPlant(const PlantSpec& spec, double eps)
      : plant_(without_bias(spec), PlantState{}),
        bias_(spec.disturbance.bias),
        mass_(spec.model.mass),
        eps_(eps) {}

  Vec10 f(double t, const Vec10& x, const Vec5d& tau) const {
    PlantState dx;
    const PlantState s = unpack(x);
    plant_.derivative(t, s, tau, &dx);
    for (int k = 0; k < 5; ++k) dx.nu[k] += bias_[k] * std::tanh(s.nu[k] / eps_) / mass_[k];
    return pack(dx);
  }
  // n RK4 steps of h / n with tau held, from t.
  Vec10 flow(double t, const Vec10& x0, const Vec5d& tau, double h, int n) const {
    Vec10 x = x0;
    const double dt = h / n;
    for (int i = 0; i < n; ++i) {
      const double ti = t + i * dt;
      const Vec10 k1 = f(ti, x, tau);
      const Vec10 k2 = f(ti + 0.5 * dt, x + 0.5 * dt * k1, tau);
      const Vec10 k3 = f(ti + 0.5 * dt, x + 0.5 * dt * k2, tau);
      const Vec10 k4 = f(ti + dt, x + dt * k3, tau);
      x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    return x;
  }

 private:
  static PlantSpec without_bias(PlantSpec s) {
    s.disturbance.bias.setZero();
    return s;
  }
  Plant plant_;
  Vec5d bias_, mass_;
  double eps_;
};

class MinTimeTnlp : public Ipopt::TNLP {
 public:
  MinTimeTnlp(const Scenario& s, std::size_t i, const MinTimeOptions& o, const WarmStart* warm,
              const MinTimeResult* restart, MinTimeResult* out)
      : o_(o),
        spec_(plant_spec(s, i)),
        plant_(spec_, o.sign_smoothing),
        warm_(warm),
        restart_(restart),
        out_(out) {
    const ControllerConfig c = controller_config(s, i);
    slot_.ref = c.reference;
    slot_.offset = c.offset.cast<double>();
    x0_.eta = s.vehicles[i].eta0;
    x0_.nu.setZero();
    nu_max_ = s.nu_max;
    tau_max_ = s.tau_max;
    z_min_ = s.z_min;
    z_max_ = s.z_max;
    theta_max_ = s.theta_max;
    force_unit_ = o.scale_forces ? Vec5d::Ones() : tau_max_;
    K_ = o.intervals;
    M_ = o.hold_intervals;
    n_int_ = K_ + M_;
    if (o.exact_hessian) build_hessian_structure();
  }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = 1 + kX * (n_int_ + 1) + kU * n_int_;
    m = kX * n_int_ + kBand * (M_ + 1);
    nnz_jac = n_int_ * (kX * (kX + kU + 1) + kX) + (M_ + 1) * (4 + 2 + 2);
    nnz_h = static_cast<Ipopt::Index>(h_rows_.size());
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index m,
                       Ipopt::Number* gl, Ipopt::Number* gu) override {
    for (Ipopt::Index k = 0; k < n; ++k) {
      xl[k] = -2e19;
      xu[k] = 2e19;
    }
    xl[0] = 0.5;
    xu[0] = 300.0;
    for (int nd = 0; nd <= n_int_; ++nd) {
      double* lo = xl + xi(nd);
      double* hi = xu + xi(nd);
      if (nd == 0) {
        const Vec10 v = pack(x0_);
        for (int k = 0; k < kX; ++k) lo[k] = hi[k] = v[k];
        continue;
      }
      lo[2] = z_min_;
      hi[2] = z_max_;
      lo[3] = -theta_max_;
      hi[3] = theta_max_;
      for (int k = 0; k < 5; ++k) {
        lo[5 + k] = -nu_max_[k];
        hi[5 + k] = nu_max_[k];
      }
    }
    // Forces are optimised as shares of tau_max: hundreds of newtons against metres and
    // metres per second leave the limited-memory Hessian badly scaled otherwise.
    for (int iv = 0; iv < n_int_; ++iv) {
      for (int k = 0; k < kU; ++k) {
        xl[ui(iv) + k] = -force_unit_[k];
        xu[ui(iv) + k] = force_unit_[k];
      }
    }
    for (Ipopt::Index r = 0; r < kX * n_int_; ++r) gl[r] = gu[r] = 0.0;
    for (int j = 0; j <= M_; ++j) {
      const int r = kX * n_int_ + kBand * j;
      gl[r] = -2e19;
      gu[r] = o_.band_position * o_.band_position;
      gl[r + 1] = gl[r + 2] = -o_.band_angle;
      gu[r + 1] = gu[r + 2] = o_.band_angle;
    }
    (void)m;
    return true;
  }

  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                          Ipopt::Number* z_l, Ipopt::Number* z_u, Ipopt::Index m, bool init_lambda,
                          Ipopt::Number* lambda) override {
    if (restart_ != nullptr) {
      // The previous stage's point of the same problem, multipliers included.
      const MinTimeResult& p = *restart_;
      if (init_x) std::copy(p.primal.begin(), p.primal.begin() + n, x);
      if (init_z) {
        std::copy(p.bound_lower.begin(), p.bound_lower.begin() + n, z_l);
        std::copy(p.bound_upper.begin(), p.bound_upper.begin() + n, z_u);
      }
      if (init_lambda) std::copy(p.multipliers.begin(), p.multipliers.begin() + m, lambda);
      return true;
    }
    if (init_z || init_lambda) return false;  // only a restart has multipliers
    if (warm_ != nullptr && warm_->t.size() >= 2) {
      warm_start(x);
      return true;
    }
    // Straight line to where the slot will be at a guessed arrival time, at a speed the box
    // allows, then the slot itself over the hold window.
    const double v = 0.7 * nu_max_.head<3>().norm();
    double T = 10.0;
    for (int it = 0; it < 20; ++it) {
      Vec5d e, rate;
      slot_.at(T, &e, &rate);
      T = std::max(1.0, (e.head<3>() - x0_.eta.head<3>()).norm() / v);
    }
    x[0] = T;
    for (int nd = 0; nd <= n_int_; ++nd) {
      const double t = node_time(T, nd);
      Vec5d e, rate;
      slot_.at(t, &e, &rate);
      Vec5d eta = e;
      Vec5d eta_dot = rate;
      if (nd < K_) {
        const double a = static_cast<double>(nd) / K_;
        Vec5d slot_T, rate_T;
        slot_.at(T, &slot_T, &rate_T);
        eta = (1 - a) * x0_.eta + a * slot_T;
        eta_dot = (slot_T - x0_.eta) / T;
      }
      if (nd == 0) eta = x0_.eta;
      eta[3] = std::clamp(eta[3], -0.9 * theta_max_, 0.9 * theta_max_);
      Vec5d nu = kinematics_J_inv(eta) * eta_dot;
      if (nd == 0) nu.setZero();
      for (int k = 0; k < 5; ++k) nu[k] = std::clamp(nu[k], -0.9 * nu_max_[k], 0.9 * nu_max_[k]);
      PlantState s;
      s.eta = eta;
      s.nu = nu;
      const Vec10 p = pack(s);
      for (int k = 0; k < kX; ++k) x[xi(nd) + k] = p[k];
    }
    for (int iv = 0; iv < n_int_; ++iv) {
      for (int k = 0; k < kU; ++k) x[ui(iv) + k] = 0.0;
    }
    return true;
  }

  // The given trajectory, interpolated at the nodes of its own arrival time and clipped into
  // the boxes (IPOPT starts from a point inside the variable bounds anyway).
  void warm_start(Ipopt::Number* x) const {
    const WarmStart& w = *warm_;
    const double T = std::clamp(w.arrival, 0.5, 300.0);
    x[0] = T;
    auto locate = [&](double t, double* a) {
      const auto it = std::upper_bound(w.t.begin(), w.t.end(), t);
      std::size_t k = it == w.t.begin() ? 0 : static_cast<std::size_t>(it - w.t.begin()) - 1;
      k = std::min(k, w.t.size() - 2);
      *a = std::clamp((t - w.t[k]) / (w.t[k + 1] - w.t[k]), 0.0, 1.0);
      return k;
    };
    for (int nd = 0; nd <= n_int_; ++nd) {
      double a = 0;
      const std::size_t k = locate(node_time(T, nd), &a);
      PlantState st;
      st.eta = (1 - a) * w.x[k].eta + a * w.x[k + 1].eta;
      st.eta[4] = w.x[k].eta[4] + a * wrap_angle(w.x[k + 1].eta[4] - w.x[k].eta[4]);
      st.nu = (1 - a) * w.x[k].nu + a * w.x[k + 1].nu;
      if (nd == 0) st = x0_;
      st.eta[2] = std::clamp(st.eta[2], z_min_, z_max_);
      st.eta[3] = std::clamp(st.eta[3], -theta_max_, theta_max_);
      for (int c = 0; c < 5; ++c) st.nu[c] = std::clamp(st.nu[c], -nu_max_[c], nu_max_[c]);
      const Vec10 p = pack(st);
      for (int c = 0; c < kX; ++c) x[xi(nd) + c] = p[c];
    }
    for (int iv = 0; iv < n_int_; ++iv) {
      double a = 0;
      const std::size_t k = locate(0.5 * (node_time(T, iv) + node_time(T, iv + 1)), &a);
      for (int c = 0; c < kU; ++c) {
        x[ui(iv) + c] = std::clamp(w.tau[k][c] / tau_max_[c], -1.0, 1.0) * force_unit_[c];
      }
    }
  }

  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    f = x[0];
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number*, bool, Ipopt::Number* g) override {
    for (Ipopt::Index k = 0; k < n; ++k) g[k] = 0.0;
    g[0] = 1.0;
    return true;
  }

  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Number* g) override {
    const double T = x[0];
    for (int iv = 0; iv < n_int_; ++iv) {
      const Vec10 d = node(x, iv + 1) - shoot(T, iv, node(x, iv), force(x, iv));
      for (int k = 0; k < kX; ++k) g[kX * iv + k] = d[k];
    }
    for (int j = 0; j <= M_; ++j) {
      const Vec10 s = node(x, K_ + j);
      Vec5d e, rate;
      slot_.at(node_time(T, K_ + j), &e, &rate);
      const int r = kX * n_int_ + kBand * j;
      g[r] = (s.head<3>() - e.head<3>()).squaredNorm();
      g[r + 1] = s[3] - e[3];
      g[r + 2] = wrap_angle(s[4] - e[4]);
    }
    return true;
  }

  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index,
                  Ipopt::Index* irow, Ipopt::Index* jcol, Ipopt::Number* val) override {
    int e = 0;
    if (val == nullptr) {
      for (int iv = 0; iv < n_int_; ++iv) {
        for (int r = 0; r < kX; ++r) {
          const int row = kX * iv + r;
          irow[e] = row;
          jcol[e++] = 0;
          for (int c = 0; c < kX; ++c) {
            irow[e] = row;
            jcol[e++] = xi(iv) + c;
          }
          for (int c = 0; c < kU; ++c) {
            irow[e] = row;
            jcol[e++] = ui(iv) + c;
          }
          irow[e] = row;
          jcol[e++] = xi(iv + 1) + r;
        }
      }
      for (int j = 0; j <= M_; ++j) {
        const int r = kX * n_int_ + kBand * j;
        const int xs = xi(K_ + j);
        const int cols0[4] = {0, xs, xs + 1, xs + 2};
        for (int c : cols0) {
          irow[e] = r;
          jcol[e++] = c;
        }
        irow[e] = r + 1;
        jcol[e++] = 0;
        irow[e] = r + 1;
        jcol[e++] = xs + 3;
        irow[e] = r + 2;
        jcol[e++] = 0;
        irow[e] = r + 2;
        jcol[e++] = xs + 4;
      }
      return true;
    }
    const double T = x[0];
    for (int iv = 0; iv < n_int_; ++iv) {
      const Vec10 xn = node(x, iv);
      const Vec5d un = force(x, iv);
      // Central differences of the shooting map in T, x_n and tau_n.
      Eigen::Matrix<double, kX, 1 + kX + kU> jac;
      for (int c = 0; c < 1 + kX + kU; ++c) {
        double Tp = T, Tm = T;
        Vec10 xp = xn, xm = xn;
        Vec5d up = un, um = un;
        double step;
        if (c == 0) {
          step = 1e-6 * std::max(1.0, T);
          Tp += step;
          Tm -= step;
        } else if (c <= kX) {
          step = 1e-6 * std::max(1.0, std::fabs(xn[c - 1]));
          xp[c - 1] += step;
          xm[c - 1] -= step;
        } else {
          step = 1e-6 * std::max(1.0, std::fabs(un[c - 1 - kX]));
          up[c - 1 - kX] += step;
          um[c - 1 - kX] -= step;
        }
        jac.col(c) = (shoot(Tp, iv, xp, up) - shoot(Tm, iv, xm, um)) / (2 * step);
      }
      for (int r = 0; r < kX; ++r) {
        val[e++] = -jac(r, 0);
        for (int c = 0; c < kX; ++c) val[e++] = -jac(r, 1 + c);
        for (int c = 0; c < kU; ++c) val[e++] = -jac(r, 1 + kX + c) * tau_max_[c] / force_unit_[c];
        val[e++] = 1.0;
      }
    }
    for (int j = 0; j <= M_; ++j) {
      const Vec10 s = node(x, K_ + j);
      Vec5d ref, rate;
      slot_.at(node_time(T, K_ + j), &ref, &rate);
      const Eigen::Vector3d dp = s.head<3>() - ref.head<3>();
      // Node times of the hold window are T + j h_hold: d t / d T = 1.
      val[e++] = -2.0 * dp.dot(rate.head<3>());
      val[e++] = 2.0 * dp[0];
      val[e++] = 2.0 * dp[1];
      val[e++] = 2.0 * dp[2];
      val[e++] = -rate[3];
      val[e++] = 1.0;
      val[e++] = -rate[4];
      val[e++] = 1.0;
    }
    return true;
  }

  // Hessian of the Lagrangian. The shooting map of an interval depends on 16 variables (T, its
  // start node, its force); its second derivatives are second differences of lambda^T F, an
  // error in the curvature only (the constraints and their Jacobian stay as they are). The band
  // constraints are differentiated by hand.
  bool eval_h(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number, Ipopt::Index,
              const Ipopt::Number* lambda, bool, Ipopt::Index nele, Ipopt::Index* irow,
              Ipopt::Index* jcol, Ipopt::Number* val) override {
    if (val == nullptr) {
      for (Ipopt::Index e = 0; e < nele; ++e) {
        irow[e] = h_rows_[static_cast<std::size_t>(e)];
        jcol[e] = h_cols_[static_cast<std::size_t>(e)];
      }
      return true;
    }
    std::fill(val, val + nele, 0.0);
    if (lambda == nullptr) return true;  // the objective T is linear
    const double T = x[0];
    for (int iv = 0; iv < n_int_; ++iv) {
      Block z;
      z[0] = T;
      z.segment<kX>(1) = node(x, iv);
      z.tail<kU>() = Eigen::Map<const Vec5d>(x + ui(iv));
      const Vec10 lam = Eigen::Map<const Vec10>(lambda + kX * iv);
      // The constraint is x_{n+1} - F(z): its curvature is that of -lambda^T F.
      auto phi = [&](const Block& zz) { return -lam.dot(shoot_block(iv, zz)); };
      Block step;
      for (int a = 0; a < kBlock; ++a) step[a] = 1e-4 * std::max(1.0, std::fabs(z[a]));
      // Forward second differences (1 + 16 + 136 shoots per interval instead of 1 + 32 + 480 for
      // central ones): an O(h) error in the curvature slows the Newton steps' convergence
      // a little, the constraints and the answer stay exact.
      const double p0 = phi(z);
      Block plus;
      for (int a = 0; a < kBlock; ++a) {
        Block zp = z;
        zp[a] += step[a];
        plus[a] = phi(zp);
      }
      const int* slot = &h_block_[static_cast<std::size_t>(iv) * kBlockPairs];
      int pair = 0;
      for (int a = 0; a < kBlock; ++a) {
        for (int b = 0; b <= a; ++b) {
          Block zz = z;
          zz[a] += step[a];
          zz[b] += step[b];
          val[slot[pair++]] += (phi(zz) - plus[a] - plus[b] + p0) / (step[a] * step[b]);
        }
      }
    }
    for (int j = 0; j <= M_; ++j) {
      const Vec10 s = node(x, K_ + j);
      const double t = node_time(T, K_ + j);
      Vec5d ref, rate, ref_p, rate_p, ref_m, rate_m;
      slot_.at(t, &ref, &rate);
      const double dt = 1e-4;
      slot_.at(t + dt, &ref_p, &rate_p);
      slot_.at(t - dt, &ref_m, &rate_m);
      const Vec5d acc = (rate_p - rate_m) / (2 * dt);
      const int r = kX * n_int_ + kBand * j;
      const Eigen::Vector3d dp = s.head<3>() - ref.head<3>();
      const int* slot = &h_band_[static_cast<std::size_t>(j) * kBandEntries];
      for (int k = 0; k < 3; ++k) {
        val[slot[2 * k]] += 2.0 * lambda[r];
        val[slot[2 * k + 1]] += -2.0 * lambda[r] * rate[k];
      }
      val[slot[6]] +=
          lambda[r] * (2.0 * rate.head<3>().squaredNorm() - 2.0 * dp.dot(acc.head<3>())) -
          lambda[r + 1] * acc[3] - lambda[r + 2] * acc[4];
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number* z_l, const Ipopt::Number* z_u, Ipopt::Index m,
                         const Ipopt::Number*, const Ipopt::Number* lambda, Ipopt::Number,
                         const Ipopt::IpoptData* data, Ipopt::IpoptCalculatedQuantities*) override {
    out_->solved = status == Ipopt::SUCCESS || status == Ipopt::STOP_AT_ACCEPTABLE_POINT;
    out_->iterations += data != nullptr ? data->iter_count() : 0;
    out_->primal.assign(x, x + n);
    out_->bound_lower.assign(z_l, z_l + n);
    out_->bound_upper.assign(z_u, z_u + n);
    out_->multipliers.assign(lambda, lambda + m);
    out_->time = x[0];
    out_->transit_intervals = K_;
    out_->t.clear();
    out_->x.clear();
    out_->tau.clear();
    for (int nd = 0; nd <= n_int_; ++nd) {
      out_->t.push_back(node_time(x[0], nd));
      out_->x.push_back(unpack(node(x, nd)));
      if (nd < n_int_) out_->tau.push_back(force(x, nd));
    }
  }

  static double node_time(double T, int nd, int K, int M, double hold) {
    return nd <= K ? T * nd / K : T + hold * (nd - K) / M;
  }

 private:
  int xi(int nd) const { return 1 + kX * nd; }
  int ui(int iv) const { return 1 + kX * (n_int_ + 1) + kU * iv; }
  double node_time(double T, int nd) const { return node_time(T, nd, K_, M_, o_.hold); }
  double interval(double T, int iv) const { return iv < K_ ? T / K_ : o_.hold / M_; }
  Vec10 node(const Ipopt::Number* x, int nd) const { return Eigen::Map<const Vec10>(x + xi(nd)); }
  Vec5d force(const Ipopt::Number* x, int iv) const {
    return Eigen::Map<const Vec5d>(x + ui(iv)).cwiseProduct(tau_max_).cwiseQuotient(force_unit_);
  }
  Vec10 shoot(double T, int iv, const Vec10& x, const Vec5d& u) const {
    return plant_.flow(node_time(T, iv), x, u, interval(T, iv), o_.substeps);
  }

  // One interval's variables in the optimiser's units: T, the start node, the force.
  static constexpr int kBlock = 1 + kX + kU;
  static constexpr int kBlockPairs = kBlock * (kBlock + 1) / 2;
  static constexpr int kBandEntries = 7;
  using Block = Eigen::Matrix<double, kBlock, 1>;
  Vec10 shoot_block(int iv, const Block& z) const {
    const Vec5d u = z.tail<kU>().cwiseProduct(tau_max_).cwiseQuotient(force_unit_);
    return shoot(z[0], iv, z.segment<kX>(1), u);
  }

  // Lower-triangle entries of the Lagrangian's Hessian, each (row, col) once: per interval the
  // dense block of its 16 variables (T is shared, so its entries collect every interval's), per
  // hold node the band constraint's (position, position) and (position, T) entries.
  void build_hessian_structure() {
    std::map<std::pair<int, int>, int> index;
    auto entry = [&](int r, int c) {
      if (r < c) std::swap(r, c);
      const auto it = index.emplace(std::make_pair(r, c), static_cast<int>(h_rows_.size()));
      if (it.second) {
        h_rows_.push_back(r);
        h_cols_.push_back(c);
      }
      return it.first->second;
    };
    for (int iv = 0; iv < n_int_; ++iv) {
      int col[kBlock];
      col[0] = 0;
      for (int c = 0; c < kX; ++c) col[1 + c] = xi(iv) + c;
      for (int c = 0; c < kU; ++c) col[1 + kX + c] = ui(iv) + c;
      for (int a = 0; a < kBlock; ++a) {
        for (int b = 0; b <= a; ++b) h_block_.push_back(entry(col[a], col[b]));
      }
    }
    for (int j = 0; j <= M_; ++j) {
      const int xs = xi(K_ + j);
      for (int k = 0; k < 3; ++k) {
        h_band_.push_back(entry(xs + k, xs + k));
        h_band_.push_back(entry(xs + k, 0));
      }
      h_band_.push_back(entry(0, 0));
    }
  }

  MinTimeOptions o_;
  PlantSpec spec_;
  SmoothPlant plant_;
  const WarmStart* warm_;
  const MinTimeResult* restart_;
  MinTimeResult* out_;
  Slot slot_;
  PlantState x0_;
  Vec5d nu_max_, tau_max_;
  Vec5d force_unit_;  // optimisation variable = force_unit * tau / tau_max
  double z_min_ = 0, z_max_ = 0, theta_max_ = 0;
  int K_ = 0, M_ = 0, n_int_ = 0;
  std::vector<Ipopt::Index> h_rows_, h_cols_;  // Hessian structure (lower triangle)
  std::vector<int> h_block_;                   // per interval, kBlockPairs entry numbers
  std::vector<int> h_band_;                    // per hold node, kBandEntries entry numbers
};

const char* status_text(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return "optimal";
    case Ipopt::Solved_To_Acceptable_Level:
      return "acceptable";
    case Ipopt::Infeasible_Problem_Detected:
      return "infeasible";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "iteration limit";
    case Ipopt::Restoration_Failed:
      return "restoration failed";
    default:
      return "failed";
  }
}

}  // namespace

WarmStart warm_start_from_run(const RunLog& log, std::size_t vehicle, double arrival) {
  WarmStart w;
  w.arrival = arrival;
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    const VehicleSample& v = log.steps[k][vehicle];
    w.t.push_back(log.t[k]);
    PlantState x;
    x.eta = v.eta;
    x.nu = v.nu;
    w.x.push_back(x);
    w.tau.push_back(v.tau_applied);
  }
  return w;
}

namespace {

// One IPOPT run of the problem with the bias term's sign smoothed over `eps`, from `warm` (or the
// straight line) or, if given, from the point and multipliers of a previous run.
void solve_stage(const Scenario& s, std::size_t vehicle, const MinTimeOptions& o, double eps,
                 const WarmStart* warm, const MinTimeResult* restart, MinTimeResult* r) {
  MinTimeOptions os = o;
  os.sign_smoothing = eps;
  Ipopt::SmartPtr<Ipopt::TNLP> nlp = new MinTimeTnlp(s, vehicle, os, warm, restart, r);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", o.verbose ? 5 : 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("hessian_approximation",
                                 o.exact_hessian ? "exact" : "limited-memory");
  app->Options()->SetStringValue("mu_strategy", o.monotone_barrier ? "monotone" : "adaptive");
  app->Options()->SetNumericValue("tol", o.tolerance);
  app->Options()->SetNumericValue("constr_viol_tol", 1e-8);
  app->Options()->SetNumericValue("acceptable_tol", o.acceptable_tolerance);
  app->Options()->SetIntegerValue("max_iter", o.max_iterations);
  if (restart != nullptr && o.restart_multipliers) {
    // Start at the previous optimum with its multipliers and a small barrier parameter, not
    // pushed back into the interior: the next stage's optimum is close.
    app->Options()->SetStringValue("warm_start_init_point", "yes");
    app->Options()->SetNumericValue("mu_init", 1e-6);
    app->Options()->SetNumericValue("warm_start_bound_push", 1e-9);
    app->Options()->SetNumericValue("warm_start_bound_frac", 1e-9);
    app->Options()->SetNumericValue("warm_start_slack_bound_push", 1e-9);
    app->Options()->SetNumericValue("warm_start_slack_bound_frac", 1e-9);
    app->Options()->SetNumericValue("warm_start_mult_bound_push", 1e-9);
  }
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    r->solved = false;
    r->status = "IPOPT did not initialise";
    return;
  }
  const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(nlp);
  r->status = status_text(st);
  r->solved =
      r->solved && (st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level);
}

}  // namespace

MinTimeResult solve_min_time(const Scenario& s, std::size_t vehicle, const MinTimeOptions& o,
                             const WarmStart* warm) {
  // Continuation in the smoothing width: each wider stage is a smoother problem whose optimum
  // starts the next; the last stage is the problem itself (o.sign_smoothing), and only its
  // status counts.
  std::vector<double> widths;
  for (double eps : o.smoothing_continuation) {
    if (eps > o.sign_smoothing) widths.push_back(eps);
  }
  widths.push_back(o.sign_smoothing);
  MinTimeResult r, previous;
  for (std::size_t k = 0; k < widths.size(); ++k) {
    const bool restart = k > 0 && previous.primal.size() > 0;
    MinTimeResult stage;
    stage.iterations = previous.iterations;
    solve_stage(s, vehicle, o, widths[k], warm, restart ? &previous : nullptr, &stage);
    previous = std::move(stage);
  }
  r = std::move(previous);
  return r;
}

MinTimeCheck min_time_check(const Scenario& s, std::size_t vehicle, const MinTimeResult& r,
                            const MinTimeOptions& o) {
  MinTimeCheck c;
  if (r.x.empty()) return c;
  const PlantSpec spec = plant_spec(s, vehicle);
  const ControllerConfig cfg = controller_config(s, vehicle);
  Plant plant(spec, r.x[0]);
  for (std::size_t iv = 0; iv < r.tau.size(); ++iv) {
    for (int k = 0; k < 5; ++k) {
      c.force_excess = std::max(c.force_excess, std::fabs(r.tau[iv][k]) - s.tau_max[k]);
    }
    // Each interval restarts from the returned node, as the shooting constraints do.
    plant = Plant(spec, r.x[iv]);
    const double h = r.t[iv + 1] - r.t[iv];
    const double dt = h / o.substeps;
    for (int i = 0; i < o.substeps; ++i) {
      plant.step(r.t[iv] + i * dt, dt, r.tau[iv]);
      const PlantState& x = plant.state();
      for (int k = 0; k < 5; ++k) {
        c.velocity_excess = std::max(c.velocity_excess, std::fabs(x.nu[k]) - s.nu_max[k]);
      }
      c.state_excess = std::max({c.state_excess, x.eta[2] - s.z_max, s.z_min - x.eta[2],
                                 std::fabs(x.eta[3]) - s.theta_max});
    }
    const Vec10 d = pack(plant.state()) - pack(r.x[iv + 1]);
    c.state_defect = std::max(c.state_defect, d.cwiseAbs().maxCoeff());
  }
  for (std::size_t nd = static_cast<std::size_t>(r.transit_intervals); nd < r.x.size(); ++nd) {
    const ReferenceSample ref = reference_at(cfg.reference, static_cast<real_t>(r.t[nd]));
    const Vec5d e = r.x[nd].eta - (ref.eta.cast<double>() + cfg.offset.cast<double>());
    c.band_excess =
        std::max({c.band_excess, e.head<3>().norm() - o.band_position,
                  std::fabs(e[3]) - o.band_angle, std::fabs(wrap_angle(e[4])) - o.band_angle});
  }
  c.force_excess = std::max(0.0, c.force_excess);
  c.velocity_excess = std::max(0.0, c.velocity_excess);
  c.state_excess = std::max(0.0, c.state_excess);
  c.band_excess = std::max(0.0, c.band_excess);
  return c;
}

}  // namespace auv::sim
