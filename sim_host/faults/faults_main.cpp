// auv_faults: the fault campaign (docs/faults.md).
//   auv_faults -s sim_host/scenarios/paper.toml -o DIR [--duration 90] [--only nav_nan,...]
// Writes DIR/faults.md (the table) and prints it. Exit 2 on a bad file or flag.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "sim_host/faults/campaign.hpp"

int main(int argc, char** argv) {
  using namespace auv::sim;
  CLI::App app("Fault campaign: every [[faults]] kind under each scheme, CAN SIL in-process");
  std::string scenario, out, only;
  CampaignOptions o;
  app.add_option("-s,--scenario", scenario, "Scenario file")->required();
  app.add_option("-o,--out", out, "Results folder (faults.md)")->required();
  app.add_option("--duration", o.duration, "Run length (s)")->capture_default_str();
  app.add_option("--only", only, "Comma-separated fault kinds (default: all)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  if (!(o.duration > o.fault_end + 5.0) || !std::isfinite(o.duration) || o.duration > 3600) {
    std::fprintf(stderr, "error: --duration: expected a number in (%g, 3600] s\n",
                 o.fault_end + 5.0);
    return 2;
  }
  std::stringstream ss(only);
  std::string name;
  while (std::getline(ss, name, ',')) {
    FaultKind k;
    if (!parse_fault_kind(name, &k)) {
      std::fprintf(stderr, "error: --only: unknown fault \"%s\"; expected some of: %s\n",
                   name.c_str(), kFaultKindNames);
      return 2;
    }
    o.kinds.push_back(k);
  }
  Scenario s;
  try {
    s = load_scenario(scenario);
  } catch (const ScenarioError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  try {
    const std::vector<CampaignRow> rows = run_campaign(s, o, true);
    const std::string table = campaign_markdown(rows);
    std::filesystem::create_directories(out);
    std::ofstream(std::filesystem::path(out) / "faults.md") << table;
    std::cout << table;
    bool ok = true;
    for (const CampaignRow& r : rows) ok = ok && r.nan_commands == 0 && r.force_violations == 0;
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
