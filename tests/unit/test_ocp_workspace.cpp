// The solver's workspace has a defined initial state however it is created: a solve reads the
// face flags (state face, input face, kept factors) before it writes them, so a workspace
// declared without an initialiser (`OcpWorkspace<Dims> w;`, as tests, the benchmark and the
// IPOPT cross-check do) must not leave them indeterminate.
#include <catch2/catch.hpp>
#include <cstring>
#include <new>
#include <vector>

#include "firmware/control/mpc/gn_sqp.hpp"
#include "tests/support/dlmpc_instances.hpp"

using namespace auv;
using test::Dims;
using test::DlmpcInstance;
using Workspace = OcpWorkspace<Dims>;

namespace {

// Storage for one workspace, filled with a byte pattern through volatile stores (so the fill
// cannot be dropped as a dead store before the object's lifetime begins).
struct WorkspaceStorage {
  alignas(Workspace) unsigned char bytes[sizeof(Workspace)];
  explicit WorkspaceStorage(unsigned char fill) {
    volatile unsigned char* b = bytes;
    for (std::size_t i = 0; i < sizeof(bytes); ++i) b[i] = fill;
  }
  // Default-initialisation over the pattern, exactly as a declaration without initialiser.
  Workspace* create() { return new (bytes) Workspace; }
};

template <class T>
bool all_bytes_zero(const T& x) {
  unsigned char raw[sizeof(T)];
  std::memcpy(raw, &x, sizeof(T));  // the bytes only: never loads an invalid bool
  for (unsigned char c : raw) {
    if (c != 0) return false;
  }
  return true;
}

const std::vector<DlmpcInstance>& instances() {
  static const std::vector<DlmpcInstance> v =
      test::record_instances("paper_dlmpc.toml", 30.0, 10, 20.0, 40);
  return v;
}

template <class Solver, class Problem>
void check_independent_of_storage(const Problem& p, const OcpData<Dims>& d, const SolverSettings& s,
                                  const OcpSolution<Dims>& warm) {
  static WorkspaceStorage ones(0xFF), zeros(0x00);
  Workspace* a = ones.create();
  Workspace* b = zeros.create();
  OcpSolution<Dims> sa = warm, sb = warm;
  const SolverStats ta = Solver::solve(p, d, s, a, &sa);
  const SolverStats tb = Solver::solve(p, d, s, b, &sb);
  REQUIRE(ta.status == tb.status);
  REQUIRE(ta.qp_iterations == tb.qp_iterations);
  REQUIRE(ta.cost == tb.cost);
  REQUIRE(sa.lambda == sb.lambda);
  for (std::size_t k = 0; k < sa.u.size(); ++k) REQUIRE(sa.u[k] == sb.u[k]);
  for (std::size_t k = 0; k < sa.x.size(); ++k) REQUIRE(sa.x[k] == sb.x[k]);
  a->~Workspace();
  b->~Workspace();
}

}  // namespace

TEST_CASE("a default-initialised workspace starts on a defined face whatever its storage held") {
  WorkspaceStorage storage(0xFF);
  Workspace* w = storage.create();
  CHECK(all_bytes_zero(w->box_hi_on));  // no state-box term active
  CHECK(all_bytes_zero(w->box_lo_on));
  CHECK(all_bytes_zero(w->fixed));      // no input held
  CHECK(all_bytes_zero(w->face_fact));  // no stage factorised on a held face
  CHECK_FALSE(w->fact_valid);           // no factors kept
  CHECK(w->face_top == -1);
  CHECK(w->damping == R(0));
  w->~Workspace();
}

TEST_CASE("a solve does not depend on what its workspace's storage held before") {
  int n = 0;
  for (const DlmpcInstance& in : instances()) {
    if (++n % 4 != 0) continue;
    check_independent_of_storage<GaussNewtonSqp<test::Dlmpc::PositionProblem>>(
        in.position_problem, in.position_data, in.position_settings, in.position_warm);
    check_independent_of_storage<GaussNewtonSqp<test::Dlmpc::VelocityProblem>>(
        in.velocity_problem, in.velocity_data, in.velocity_settings, in.velocity_warm);
  }
  REQUIRE(n >= 8);
}
