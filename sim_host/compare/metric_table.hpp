// The comparison table: one row per scheme, one column per metric, our definitions
// (docs/results.md, sim_host/metrics). Used by `auv_sil compare` (one run per scheme) and by
// the Monte Carlo merge (median and worst over seeds). Fixed formatting: the same summaries
// always give the same bytes (the determinism test compares table.md byte for byte).
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "sim_host/metrics/metrics.hpp"

namespace auv::sim {

// The metrics in table order. kNever marks "did not converge" (convergence time only).
enum MetricColumn : std::size_t {
  kConvergenceTime = 0,  // s
  kTrackedMeanError,     // m, mean |p_3 - p_3r| over t >= 130 s
  kRmsPositionError,     // m, whole run, all vehicles
  kSteadyMaxError,       // m, max_i |p_i - p_ir| over t >= 130 s
  kPeakForce,            // N, max |X|, |Y|, |Z| commanded
  kPeakMoment,           // N m, max |M|, |N| commanded
  kControlEnergy,        // N^2 s, sum_i int |tau_i|^2 dt
  kTotalVariation,       // N, sum_i sum_k |tau_i(k+1) - tau_i(k)|_1
  kForceViolations,      // count
  kVelocityViolations,   // count
  kStateViolations,      // count
  kControllerFaults,     // count
  kForceTimeOutside,     // s, at the plant rate, summed over vehicles and axes
  kVelocityTimeOutside,  // s, at the plant rate, summed over vehicles and axes
  kVelocityExcess,       // %, largest (|nu| - nu_max) / nu_max at the plant rate
  kStateTimeOutside,     // s, at the plant rate, summed over vehicles
  kLyapunovViolations,   // count, scheme (a) only
  kLimitRatio,           // median over vehicles of (own convergence time / own in-box limit)
  kFleetLimitRatio,      // convergence time / the slowest vehicle's in-box limit
  kMetricCount
};

inline constexpr double kNever = std::numeric_limits<double>::infinity();

struct MetricInfo {
  const char* key;         // CSV column name
  const char* header;      // Markdown column header
  const char* definition;  // printed under the table
  const char* format;      // printf format of one value
};
const MetricInfo& metric_info(std::size_t column);

// One scheme's row. values[c] is NaN when the metric does not exist for this row.
struct SchemeRow {
  std::string scheme;     // scenario spelling, e.g. "astasmc"
  bool available = true;  // false: "not available in this build" (no values)
  std::string note;       // why it is not available, or empty
  std::vector<double> values = std::vector<double>(kMetricCount, 0.0);
  std::vector<double> worst;  // Monte Carlo only: worst over seeds (values = median)
  std::size_t samples = 1;    // Monte Carlo: number of seeds merged
  // Per vehicle (and, merged, per seed and vehicle): convergence time / in-box limit
  // (infinity: that vehicle never converged). Empty when no limit is known.
  std::vector<double> limit_ratios;
};

SchemeRow row_from_summary(const std::string& scheme, const Summary& s);
SchemeRow unavailable_row(const std::string& scheme, const std::string& why);

// The paper's label for a scheme ("(a)", "(b)", "(c)") or "" for the others.
std::string paper_label(const std::string& scheme);
// Table 3 of the paper for a scheme, false if the paper has no row for it.
bool paper_table3(const std::string& scheme, double* convergence_s, double* auv3_error_m);

// Markdown table (with a definitions list underneath) and CSV, for table.md / table.csv.
std::string table_markdown(const std::vector<SchemeRow>& rows, const std::string& title);
std::string table_csv(const std::vector<SchemeRow>& rows);
// Terminal view: the paper's Table 3 beside ours, then the other metrics.
std::string table_terminal(const std::vector<SchemeRow>& rows, const std::string& title);

// The median of the ratios (mean of the two middle values for an even count), NaN if empty.
double median_ratio(std::vector<double> ratios);

// Monte Carlo: median (lower median for an even count) and worst (largest; "never" is the
// worst convergence time) of each metric over the available rows of one scheme; the limit
// ratio is the median over every (seed, vehicle) ratio instead (median_ratio).
SchemeRow merge_rows(const std::string& scheme, const std::vector<SchemeRow>& per_seed);

}  // namespace auv::sim
