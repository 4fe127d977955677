// auv_observers: the paper's Figure 4. Runs a scenario once per observer kind and compares each
// observer's earth-frame estimate d_hat_i with the simulator's true lumped disturbance d_i.
//
//   auv_observers --scenario sim_host/scenarios/paper.toml --out results/observers
//
// Writes <out>/<scheme>/observer_errors.csv (||e_i3(t)|| = ||d_hat_i - d_i|| per AUV and
// observer), observer_errors.png (via scripts/plot_observers.py; the table is printed even if
// plotting fails) and prints the summary table defined in docs/metrics.md ("Observer error").
//
// Truth: d_i = J(eta_i) M*^-1 tau_d,i with tau_d,i the lumped disturbance (4) of the true plant
// w.r.t. the nominal model, evaluated at the control instant t with the force applied over the
// preceding interval (the left limit t-). The lumped disturbance contains -Delta M nu_dot, which
// jumps with the input at every control instant; the left limit is the value the observer's
// last sample can reflect (docs/observer.md).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/model/auv_model.hpp"
#include "firmware/observer/observer_kind.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"

namespace {

using auv::sim::Vec5d;

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// ||e_i3(t_k)|| for every control instant k and vehicle i.
std::vector<std::vector<double>> estimation_errors(const auv::sim::Scenario& s,
                                                   const auv::sim::RunLog& log) {
  const std::size_t n = s.vehicles.size();
  std::vector<auv::sim::PlantSpec> plants;
  for (std::size_t i = 0; i < n; ++i) plants.push_back(auv::sim::plant_spec(s, i));
  const auv::ModelT<double> nominal =
      auv::make_model<double>(s.mass, s.linear_damping, s.quadratic_damping, 0.0);
  std::vector<std::vector<double>> e(log.t.size(), std::vector<double>(n, 0.0));
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    for (std::size_t i = 0; i < n; ++i) {
      const auv::sim::VehicleSample& v = log.steps[k][i];
      const Vec5d tau_prev = k == 0 ? Vec5d::Zero() : log.steps[k - 1][i].tau_applied;
      // The plant's own lumped force (4), at the logged true state, with the earlier force.
      auv::sim::PlantState x;
      x.eta = v.eta;
      x.nu = v.nu;
      const auv::sim::Plant plant(plants[i], x);
      const Vec5d tau_d = plant.lumped_disturbance(nominal, log.t[k], tau_prev);
      const Vec5d d = auv::kinematics_J(v.eta) * tau_d.cwiseQuotient(nominal.mass);
      e[k][i] = (v.diag.d_hat.cast<double>() - d).norm();
    }
  }
  return e;
}

struct Row {
  std::string kind;
  double t_band = 0;         // fleet: max over AUVs of the time to enter and stay in the band
  double rms_after = 0;      // fleet: max over AUVs of the RMS after that AUV's t_band
  double peak = 0;           // max over AUVs and t
  double peak_after_10 = 0;  // max over AUVs and t >= 10 s
  bool entered = true;
  std::vector<double> t_band_i, rms_i;
};

Row summarize(const std::string& kind, const std::vector<double>& t,
              const std::vector<std::vector<double>>& e, double band) {
  Row r;
  r.kind = kind;
  const std::size_t n = e.empty() ? 0 : e[0].size();
  for (std::size_t i = 0; i < n; ++i) {
    // Last instant outside the band; the band is entered for good at the next instant.
    std::size_t enter = 0;
    for (std::size_t k = 0; k < t.size(); ++k) {
      if (!(e[k][i] <= band)) enter = k + 1;
      r.peak = std::max(r.peak, e[k][i]);
      if (t[k] >= 10.0) r.peak_after_10 = std::max(r.peak_after_10, e[k][i]);
    }
    double sum = 0;
    std::size_t cnt = 0;
    for (std::size_t k = enter; k < t.size(); ++k) {
      sum += e[k][i] * e[k][i];
      ++cnt;
    }
    const bool in = enter < t.size();
    r.entered = r.entered && in;
    r.t_band_i.push_back(in ? t[enter] : NAN);
    r.rms_i.push_back(cnt > 0 ? std::sqrt(sum / static_cast<double>(cnt)) : NAN);
    if (in) r.t_band = std::max(r.t_band, t[enter]);
    if (cnt > 0) r.rms_after = std::max(r.rms_after, r.rms_i.back());
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"auv_observers: Figure 4, disturbance estimation error of every observer"};
  std::string scenario_path = std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/paper.toml";
  std::string out_dir = "results/observers";
  std::string scheme;
  std::string kinds = "fftes,ftes_homogeneous,ftes_third_order,leso";
  double duration = -1;
  double band = 0.01;
  bool no_plot = false;
  std::string python = "/usr/bin/python3";  // Debian's, which sees python3-matplotlib
  app.add_option("-s,--scenario", scenario_path, "Scenario file (TOML)")->capture_default_str();
  app.add_option("-o,--out", out_dir, "Results folder (created)")->capture_default_str();
  app.add_option("--scheme", scheme, "Override the scenario's controller scheme");
  app.add_option("--kinds", kinds, "Observer kinds to compare (comma-separated)")
      ->capture_default_str();
  app.add_option("--duration", duration, "Override the run length (s)");
  app.add_option("--band", band, "Band for the time-to-band metric (docs/metrics.md)")
      ->capture_default_str();
  app.add_flag("--no-plot", no_plot, "Do not call the plotting script");
  app.add_option("--python", python, "Python interpreter for the plot")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  const std::vector<std::string> kind_list = split(kinds);
  for (const std::string& kind : kind_list) {  // reject a misspelt kind before any run
    auv::ObserverKind k;
    if (!auv::parse_observer_kind(kind.c_str(), &k)) {
      std::cerr << "error: --kinds: unknown observer \"" << kind
                << "\"; expected one of: " << auv::kObserverKindNames << "\n";
      return 2;
    }
  }
  if (kind_list.empty()) {
    std::cerr << "error: --kinds: no observer given\n";
    return 2;
  }
  std::vector<double> t;
  std::vector<std::vector<std::vector<double>>> errors;  // [kind][k][i]
  std::string scheme_used, name;
  std::size_t n = 0;
  for (const std::string& kind : kind_list) {
    auv::sim::Scenario s;
    try {
      s = auv::sim::load_scenario(scenario_path);
      if (!scheme.empty()) s.scheme = scheme;
      if (duration > 0) s.duration = duration;
      auv::parse_observer_kind(kind.c_str(), &s.controller.observer_kind);  // checked above
      auv::sim::validate_scenario(s);
    } catch (const auv::sim::ScenarioError& e) {
      std::cerr << "error: " << e.what() << "\n";
      return 2;
    }
    auv::sim::RunLog log;
    try {
      log = auv::sim::run_sil(s);
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      return 3;
    }
    t = log.t;
    errors.push_back(estimation_errors(s, log));
    // A scheme that does not fill StepDiagnostics::d_hat would silently compare zero with d.
    bool any_estimate = false;
    for (const auto& row : log.steps) {
      for (const auv::sim::VehicleSample& v : row) any_estimate |= !v.diag.d_hat.isZero(0);
    }
    if (kind != "none" && !any_estimate) {
      std::cerr << "warning: scheme '" << s.scheme << "' reports no d_hat (StepDiagnostics::d_hat)"
                << " with observer '" << kind << "': its errors below are ||d||\n";
    }
    scheme_used = s.scheme;
    name = s.name;
    n = s.vehicles.size();
  }

  const std::filesystem::path dir = std::filesystem::path(out_dir) / scheme_used;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    std::cerr << "error: cannot create " << dir << ": " << ec.message() << "\n";
    return 4;
  }
  const std::string csv = (dir / "observer_errors.csv").string();
  {
    std::FILE* f = std::fopen(csv.c_str(), "w");
    if (f == nullptr) {
      std::cerr << "error: cannot write " << csv << "\n";
      return 4;
    }
    std::fprintf(f, "t");
    for (const std::string& kind : kind_list) {
      for (std::size_t i = 1; i <= n; ++i) std::fprintf(f, ",%s_auv%zu", kind.c_str(), i);
    }
    std::fprintf(f, "\n");
    for (std::size_t k = 0; k < t.size(); ++k) {
      std::fprintf(f, "%.3f", t[k]);
      for (std::size_t o = 0; o < kind_list.size(); ++o) {
        for (std::size_t i = 0; i < n; ++i) std::fprintf(f, ",%.9g", errors[o][k][i]);
      }
      std::fprintf(f, "\n");
    }
    if (std::fclose(f) != 0) {
      std::cerr << "error: cannot write " << csv << "\n";
      return 4;
    }
  }

  const std::string png = (dir / "observer_errors.png").string();
  bool plotted = false;
  if (!no_plot) {
    const std::string cmd = "'" + python + "' '" + std::string(AUV_SOURCE_DIR) +
                            "/scripts/plot_observers.py' '" + csv + "' '" + png + "'";
    plotted = std::system(cmd.c_str()) == 0;
    if (!plotted) std::cerr << "warning: plotting failed (" << cmd << "); table follows\n";
  }

  std::printf("Observer comparison (Figure 4): scenario '%s', scheme '%s', %zu AUVs, %.0f s\n",
              name.c_str(), scheme_used.c_str(), n, t.empty() ? 0.0 : t.back());
  std::printf("  ||e_i3|| = ||d_hat_i - d_i||, earth frame, mixed units (m/s^2, rad/s^2)\n");
  std::printf(
      "  t_band: first t after which ||e_i3|| <= %.4g for the rest of the run (max over"
      " AUVs)\n",
      band);
  std::printf("  rms:    RMS of ||e_i3|| from t_band to the end (max over AUVs)\n");
  std::printf(
      "  peak:   max of ||e_i3|| over the run; peak>=10s: over t >= 10 s (max over AUVs)"
      "\n\n");
  std::printf("  %-18s %10s %12s %12s %12s   t_band per AUV (s)\n", "observer", "t_band (s)", "rms",
              "peak", "peak>=10s");
  for (std::size_t o = 0; o < kind_list.size(); ++o) {
    const Row r = summarize(kind_list[o], t, errors[o], band);
    char tb[32];
    if (r.entered) {
      std::snprintf(tb, sizeof tb, "%10.1f", r.t_band);
    } else {
      std::snprintf(tb, sizeof tb, "%10s", "never");
    }
    char rms[32];
    if (r.entered) {
      std::snprintf(rms, sizeof rms, "%12.3e", r.rms_after);
    } else {
      std::snprintf(rms, sizeof rms, "%12s", "-");
    }
    std::printf("  %-18s %s %s %12.3e %12.3e  ", r.kind.c_str(), tb, rms, r.peak, r.peak_after_10);
    for (double ti : r.t_band_i) {
      if (std::isnan(ti)) {
        std::printf("  never");
      } else {
        std::printf(" %6.1f", ti);
      }
    }
    std::printf("\n");
  }
  std::printf("\n  results written to %s%s\n", csv.c_str(), plotted ? (" and " + png).c_str() : "");
  return 0;
}
