#include "sim_host/output/csv_log.hpp"

#include <cstdio>

namespace auv::sim {
namespace {

const char* const kEta[] = {"x", "y", "z", "theta", "psi"};
const char* const kNu[] = {"u", "v", "w", "q", "r"};
const char* const kTau[] = {"X", "Y", "Z", "M", "N"};

}  // namespace

bool write_run_csv(const std::string& path, const RunLog& log) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return false;
  const std::size_t n = log.steps.empty() ? 0 : log.steps[0].size();
  std::fprintf(f, "t");
  for (std::size_t i = 1; i <= n; ++i) {
    for (const char* c : kEta) std::fprintf(f, ",%s_%zu", c, i);
    for (const char* c : kNu) std::fprintf(f, ",%s_%zu", c, i);
    for (const char* c : kTau) std::fprintf(f, ",tau%s_%zu", c, i);
    for (const char* c : kTau) std::fprintf(f, ",tauapp%s_%zu", c, i);
    for (const char* c : kEta) std::fprintf(f, ",%sr_%zu", c, i);
    for (const char* c : kEta) std::fprintf(f, ",e%s_%zu", c, i);
    std::fprintf(f, ",epos_%zu", i);
    for (const char* c : kTau) std::fprintf(f, ",taud%s_%zu", c, i);
    for (const char* c : kTau) std::fprintf(f, ",taudhat%s_%zu", c, i);
    for (const char* c : kNu) std::fprintf(f, ",%sd_%zu", c, i);
    std::fprintf(f, ",Vp_%zu,Vv_%zu,status_%zu,iters_%zu", i, i, i, i);
  }
  std::fprintf(f, "\n");
  auto put = [f](const Vec5d& v) {
    for (int a = 0; a < 5; ++a) std::fprintf(f, ",%.9g", v[a]);
  };
  for (std::size_t k = 0; k < log.t.size(); ++k) {
    std::fprintf(f, "%.3f", log.t[k]);
    for (const VehicleSample& v : log.steps[k]) {
      put(v.eta);
      put(v.nu);
      put(v.tau_cmd);
      put(v.tau_applied);
      put(v.eta_ref);
      put(v.eta_error);
      std::fprintf(f, ",%.9g", v.position_error);
      put(v.tau_d_true);
      put(v.diag.tau_disturbance.cast<double>());
      put(v.diag.nu_desired.cast<double>());
      std::fprintf(f, ",%.9g,%.9g,%d,%d", static_cast<double>(v.diag.v_p),
                   static_cast<double>(v.diag.v_v), static_cast<int>(v.diag.status),
                   static_cast<int>(v.diag.iterations));
    }
    std::fprintf(f, "\n");
  }
  return std::fclose(f) == 0;
}

}  // namespace auv::sim
