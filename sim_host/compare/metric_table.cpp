#include "sim_host/compare/metric_table.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace auv::sim {
namespace {

const MetricInfo kInfo[kMetricCount] = {
    {"convergence_time_s", "conv. time (s)",
     "first t after which max_i |p_i - p_ir| <= 0.2 m and |theta~|, |psi~| <= 0.05 rad for the "
     "rest of the run (\"never\": not inside the band at the end)",
     "%.1f"},
    {"auv3_mean_error_m", "AUV3 mean err t>=130 s (m)",
     "mean of |p_3 - p_3r| over t >= 130 s (true positions)", "%.3g"},
    {"rms_position_error_m", "RMS pos err (m)",
     "sqrt of the mean of |p_i - p_ir|^2 over all vehicles and the whole run (transient included)",
     "%.3f"},
    {"steady_max_error_m", "max err t>=130 s (m)", "max_i |p_i - p_ir| over t >= 130 s", "%.3g"},
    {"peak_force_N", "peak |X,Y,Z| (N)", "largest commanded |tau| over the force axes X, Y, Z",
     "%.1f"},
    {"peak_moment_Nm", "peak |M,N| (N m)", "largest commanded |tau| over the moment axes M, N",
     "%.1f"},
    {"control_energy_N2s", "energy (N^2 s)", "sum_i int |tau_i|^2 dt (applied force)", "%.4g"},
    {"total_variation_N", "TV(tau) (N)",
     "sum_i sum_k |tau_i(k+1) - tau_i(k)|_1 (applied force; smoothness, lower is smoother)",
     "%.4g"},
    {"force_violations", "force viol.", "(step, vehicle, axis) with |tau_cmd| > tau_max", "%.0f"},
    {"velocity_violations", "velocity viol.",
     "(step, vehicle, axis) with |nu| > nu_max (true state; only the MPC schemes constrain nu)",
     "%.0f"},
    {"state_violations", "state viol.", "(step, vehicle) outside the depth or pitch box", "%.0f"},
    {"controller_faults", "ctrl faults", "steps where a controller returned no command", "%.0f"},
    {"force_time_outside_s", "force out (s)",
     "time with |tau_cmd| > tau_max, every plant step, summed over vehicles and axes", "%.2f"},
    {"velocity_time_outside_s", "velocity out (s)",
     "time with |nu| > nu_max (true state), every plant step, summed over vehicles and axes",
     "%.2f"},
    {"velocity_excess_pct", "velocity excess (%)",
     "largest (|nu| - nu_max) / nu_max over vehicles, axes and plant steps", "%.3g"},
    {"state_time_outside_s", "state out (s)",
     "time outside the depth or pitch box, every plant step, summed over vehicles", "%.2f"},
    {"lyapunov_violations", "Lyapunov viol.",
     "scheme (a): (step, vehicle) at which (16') or (23') was not met or a layer fell back",
     "%.0f"},
    {"limit_ratio", "conv. / in-box limit",
     "median over vehicles (Monte Carlo: over seeds and vehicles) of each vehicle's own "
     "convergence time / its in-box limit (auv_min_time: the minimum time into the band inside "
     "the same boxes; sim_host/scenarios/limits/); \"-\": limit not computed for this plant",
     "%.2f"},
    {"fleet_limit_ratio", "conv. / fleet limit",
     "convergence time / the largest in-box limit over the vehicles (\"-\": not known for all)",
     "%.2f"},
};

std::string fmt(const char* f, double v) {
  if (std::isnan(v)) return "-";
  if (std::isinf(v)) return "never";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string cell(const SchemeRow& r, std::size_t c) {
  if (!r.available) return "-";
  std::string s = fmt(kInfo[c].format, r.values[c]);
  if (!r.worst.empty()) s += " / " + fmt(kInfo[c].format, r.worst[c]);
  return s;
}

std::string row_name(const SchemeRow& r) {
  const std::string l = paper_label(r.scheme);
  return l.empty() ? r.scheme : l + " " + r.scheme;
}

// A '|' inside a Markdown table cell must be escaped.
std::string md_escape(const std::string& s) {
  std::string out;
  for (char c : s) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

std::string pad(const std::string& s, std::size_t w) {
  return s.size() >= w ? s : s + std::string(w - s.size(), ' ');
}

}  // namespace

const MetricInfo& metric_info(std::size_t column) {
  return kInfo[column];
}

SchemeRow row_from_summary(const std::string& scheme, const Summary& s) {
  SchemeRow r;
  r.scheme = scheme;
  auto& v = r.values;
  v[kConvergenceTime] = s.convergence_time < 0 ? kNever : s.convergence_time;
  v[kTrackedMeanError] = s.tracked_mean_error < 0 ? std::nan("") : s.tracked_mean_error;
  v[kRmsPositionError] = s.rms_position_error;
  // No steady window in a run shorter than steady_from: the metric does not exist.
  v[kSteadyMaxError] = s.duration < s.thresholds.steady_from ? std::nan("") : s.steady_max_error;
  v[kPeakForce] = s.max_abs_tau.head<3>().maxCoeff();
  v[kPeakMoment] = s.max_abs_tau.tail<2>().maxCoeff();
  v[kControlEnergy] = s.control_energy;
  v[kTotalVariation] = s.total_variation;
  v[kForceViolations] = static_cast<double>(s.force_violations);
  v[kVelocityViolations] = static_cast<double>(s.velocity_violations);
  v[kStateViolations] = static_cast<double>(s.state_violations);
  v[kControllerFaults] = static_cast<double>(s.controller_faults);
  v[kForceTimeOutside] = s.force_time_outside;
  v[kVelocityTimeOutside] = s.velocity_time_outside;
  v[kVelocityExcess] = 100 * s.velocity_excess_share;
  v[kStateTimeOutside] = s.state_time_outside;
  v[kLyapunovViolations] =
      s.lyapunov_checked > 0 ? static_cast<double>(s.lyapunov_violations) : std::nan("");
  v[kLimitRatio] = v[kFleetLimitRatio] = std::nan("");
  const std::size_t n = s.vehicle_limit_time.size();
  if (n > 0 && n == s.vehicle_convergence_time.size()) {
    double slowest = 0;
    bool all = true;
    for (std::size_t i = 0; i < n; ++i) {
      const double lim = s.vehicle_limit_time[i];
      if (!(lim > 0)) {  // NaN: unknown for this vehicle
        all = false;
        continue;
      }
      slowest = std::max(slowest, lim);
      const double t = s.vehicle_convergence_time[i];
      r.limit_ratios.push_back(t < 0 ? kNever : t / lim);
    }
    v[kLimitRatio] = median_ratio(r.limit_ratios);
    if (all) v[kFleetLimitRatio] = v[kConvergenceTime] / slowest;
  }
  return r;
}

double median_ratio(std::vector<double> ratios) {
  if (ratios.empty()) return std::nan("");
  std::sort(ratios.begin(), ratios.end());
  const std::size_t m = ratios.size() / 2;
  return ratios.size() % 2 == 1 ? ratios[m] : 0.5 * (ratios[m - 1] + ratios[m]);
}

SchemeRow unavailable_row(const std::string& scheme, const std::string& why) {
  SchemeRow r;
  r.scheme = scheme;
  r.available = false;
  r.note = why;
  r.values.assign(kMetricCount, std::nan(""));
  return r;
}

std::string paper_label(const std::string& scheme) {
  if (scheme == "hierarchical_dlmpc") return "(a)";
  if (scheme == "conventional_dlmpc") return "(b)";
  if (scheme == "astasmc") return "(c)";
  return "";
}

bool paper_table3(const std::string& scheme, double* convergence_s, double* auv3_error_m) {
  // Table 3 of Yan et al., JMSE 2024 (their definitions are not given; ours are below).
  if (scheme == "hierarchical_dlmpc") {
    *convergence_s = 150, *auv3_error_m = 0.508;
  } else if (scheme == "conventional_dlmpc") {
    *convergence_s = 220, *auv3_error_m = 0.830;
  } else if (scheme == "astasmc") {
    *convergence_s = 300, *auv3_error_m = 1.341;
  } else {
    return false;
  }
  return true;
}

std::string table_markdown(const std::vector<SchemeRow>& rows, const std::string& title) {
  std::ostringstream o;
  const bool mc = std::any_of(rows.begin(), rows.end(), [](auto& r) { return !r.worst.empty(); });
  o << "## " << title << "\n\n";
  if (mc) o << "Each cell: median / worst over the seeds (worst = largest).\n\n";
  o << "The two \"paper\" columns are Table 3 of Yan et al. (2024) for the paper's own scenario, "
       "shown for reference; every other column is ours, measured on this scenario.\n\n";
  o << "| scheme | paper conv. time | paper AUV3 err |";
  for (std::size_t c = 0; c < kMetricCount; ++c) o << " " << md_escape(kInfo[c].header) << " |";
  o << " status |\n|---|---|---|";
  for (std::size_t c = 0; c < kMetricCount; ++c) o << "---|";
  o << "---|\n";
  for (const SchemeRow& r : rows) {
    double pc = 0, pe = 0;
    const bool p = paper_table3(r.scheme, &pc, &pe);
    o << "| " << row_name(r) << " | " << (p ? fmt("%.0f s", pc) : "-") << " | "
      << (p ? fmt("%.3f m", pe) : "-") << " |";
    for (std::size_t c = 0; c < kMetricCount; ++c) o << " " << cell(r, c) << " |";
    std::string status = r.available ? "ok" : "not available in this build: " + r.note;
    if (mc && r.available) status += " (" + std::to_string(r.samples) + " seeds)";
    o << " " << status << " |\n";
  }
  o << "\nDefinitions (ours; the paper gives none):\n\n";
  for (std::size_t c = 0; c < kMetricCount; ++c) {
    o << "- " << kInfo[c].header << ": " << kInfo[c].definition << "\n";  // list: no escape
  }
  return o.str();
}

std::string table_csv(const std::vector<SchemeRow>& rows) {
  std::ostringstream o;
  const bool mc = std::any_of(rows.begin(), rows.end(), [](auto& r) { return !r.worst.empty(); });
  o << "scheme,label,available,samples,paper_convergence_time_s,paper_auv3_error_m";
  for (std::size_t c = 0; c < kMetricCount; ++c) {
    o << "," << kInfo[c].key;
    if (mc) o << "_median," << kInfo[c].key << "_worst";
  }
  o << ",note\n";
  auto csv_num = [](double v) {
    if (std::isnan(v)) return std::string();
    if (std::isinf(v)) return std::string("never");
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return std::string(buf);
  };
  for (const SchemeRow& r : rows) {
    double pc = std::nan(""), pe = std::nan("");
    paper_table3(r.scheme, &pc, &pe);
    o << r.scheme << "," << paper_label(r.scheme) << "," << (r.available ? 1 : 0) << ","
      << (r.available ? r.samples : 0) << "," << csv_num(pc) << "," << csv_num(pe);
    for (std::size_t c = 0; c < kMetricCount; ++c) {
      o << "," << (r.available ? csv_num(r.values[c]) : "");
      if (mc) o << "," << (r.available && !r.worst.empty() ? csv_num(r.worst[c]) : "");
    }
    std::string note = r.note;
    std::replace(note.begin(), note.end(), ',', ';');
    o << "," << note << "\n";
  }
  return o.str();
}

std::string table_terminal(const std::vector<SchemeRow>& rows, const std::string& title) {
  std::ostringstream o;
  const bool mc = std::any_of(rows.begin(), rows.end(), [](auto& r) { return !r.worst.empty(); });
  o << title << "\n";
  if (mc) o << "(ours: median / worst over seeds)\n";
  const std::size_t w0 = 24, w = mc ? 24 : 13;
  o << pad("scheme", w0) << pad("paper conv.", 13) << pad("ours conv.", w) << pad("paper AUV3", 12)
    << pad("ours AUV3", w) << "\n";
  for (const SchemeRow& r : rows) {
    double pc = 0, pe = 0;
    const bool p = paper_table3(r.scheme, &pc, &pe);
    o << pad(row_name(r), w0) << pad(p ? fmt("%.0f s", pc) : "-", 13);
    if (!r.available) {
      o << "not available in this build: " << r.note << "\n";
      continue;
    }
    o << pad(cell(r, kConvergenceTime) + (std::isinf(r.values[kConvergenceTime]) ? "" : " s"), w)
      << pad(p ? fmt("%.3f m", pe) : "-", 12) << pad(cell(r, kTrackedMeanError) + " m", w) << "\n";
  }
  o << "\n" << pad("scheme", w0);
  for (std::size_t c = kRmsPositionError; c < kMetricCount; ++c) {
    o << pad(kInfo[c].header, std::max<std::size_t>(w, std::string(kInfo[c].header).size() + 2));
  }
  o << "\n";
  for (const SchemeRow& r : rows) {
    if (!r.available) continue;
    o << pad(row_name(r), w0);
    for (std::size_t c = kRmsPositionError; c < kMetricCount; ++c) {
      o << pad(cell(r, c), std::max<std::size_t>(w, std::string(kInfo[c].header).size() + 2));
    }
    o << "\n";
  }
  o << "\nDefinitions (ours; the paper's Table 3 gives none):\n";
  for (std::size_t c = 0; c < kMetricCount; ++c) {
    o << "  " << pad(kInfo[c].header, 28) << kInfo[c].definition << "\n";
  }
  return o.str();
}

SchemeRow merge_rows(const std::string& scheme, const std::vector<SchemeRow>& per_seed) {
  std::vector<const SchemeRow*> ok;
  std::string why;
  for (const SchemeRow& r : per_seed) {
    if (r.available) {
      ok.push_back(&r);
    } else if (why.empty()) {
      why = r.note;
    }
  }
  if (ok.empty()) return unavailable_row(scheme, why.empty() ? "no seeds" : why);
  SchemeRow m;
  m.scheme = scheme;
  m.samples = ok.size();
  m.worst.assign(kMetricCount, 0.0);
  for (std::size_t c = 0; c < kMetricCount; ++c) {
    std::vector<double> v;
    for (const SchemeRow* r : ok) {
      if (!std::isnan(r->values[c])) v.push_back(r->values[c]);
    }
    if (v.empty()) {
      m.values[c] = m.worst[c] = std::nan("");
      continue;
    }
    std::sort(v.begin(), v.end());
    m.values[c] = v[(v.size() - 1) / 2];
    m.worst[c] = v.back();
  }
  for (const SchemeRow* r : ok) {
    m.limit_ratios.insert(m.limit_ratios.end(), r->limit_ratios.begin(), r->limit_ratios.end());
  }
  if (!m.limit_ratios.empty()) {
    m.values[kLimitRatio] = median_ratio(m.limit_ratios);
    m.worst[kLimitRatio] = *std::max_element(m.limit_ratios.begin(), m.limit_ratios.end());
  }
  return m;
}

}  // namespace auv::sim
