#include "sim_host/faults/fault_plan.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace auv::sim {
namespace {

// A uniform number in [0, 1) from (seed, fault, vehicle, step): the same on every run.
double uniform_at(std::uint64_t seed, std::size_t fault, std::size_t vehicle, std::uint64_t step) {
  std::uint64_t z = seed ^ (0xD1B54A32D192ED03ull * (fault + 1)) ^
                    (0xABC98388FB8FAC03ull * (vehicle + 1)) ^ (0x8CB92BA72F3D8DD7ull * (step + 1));
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0);
}

std::uint64_t step_index(double t, double period) {
  return static_cast<std::uint64_t>(std::llround(t / period));
}

}  // namespace

const char* fault_kind_name(FaultKind k) {
  switch (k) {
    case FaultKind::kNavDropout:
      return "nav_dropout";
    case FaultKind::kNavFrozen:
      return "nav_frozen";
    case FaultKind::kNavNan:
      return "nav_nan";
    case FaultKind::kNavJump:
      return "nav_jump";
    case FaultKind::kNavBias:
      return "nav_bias";
    case FaultKind::kNavDelay:
      return "nav_delay";
    case FaultKind::kBroadcastLoss:
      return "broadcast_loss";
    case FaultKind::kBroadcastDelay:
      return "broadcast_delay";
    case FaultKind::kBroadcastDuplicate:
      return "broadcast_duplicate";
    case FaultKind::kThrusterStuck:
      return "thruster_stuck";
    case FaultKind::kThrusterWeak:
      return "thruster_weak";
    case FaultKind::kBusOff:
      return "bus_off";
    case FaultKind::kBroadcastReorder:
      return "broadcast_reorder";
    case FaultKind::kSolverCaps:
      return "solver_caps";
    case FaultKind::kStepOverrun:
      return "step_overrun";
    case FaultKind::kNodeKill:
      return "node_kill";
    case FaultKind::kNodeStop:
      return "node_stop";
  }
  return "?";
}

bool parse_fault_kind(const std::string& name, FaultKind* out) {
  for (int k = 0; k <= static_cast<int>(FaultKind::kNodeStop); ++k) {
    const auto kind = static_cast<FaultKind>(k);
    if (name == fault_kind_name(kind)) {
      *out = kind;
      return true;
    }
  }
  return false;
}

FaultPlan::FaultPlan(const std::vector<FaultSpec>& faults, std::uint64_t seed, std::size_t vehicles,
                     double nav_period, double control_period)
    : faults_(faults),
      seed_(seed),
      nav_period_(nav_period),
      control_period_(control_period),
      history_(vehicles),
      frozen_valid_(vehicles, false),
      frozen_(vehicles) {}

double FaultPlan::last_end() const {
  double e = 0;
  for (const FaultSpec& f : faults_) e = std::max(e, f.end);
  return e;
}

bool FaultPlan::bus_off(std::size_t i, double t) const {
  for (const FaultSpec& f : faults_) {
    if (f.kind == FaultKind::kBusOff && f.vehicle == i && f.active(t)) return true;
  }
  return false;
}

bool FaultPlan::navigation(std::size_t i, double t, const NavSolution& sample, NavSolution* out) {
  if (faults_.empty()) {
    *out = sample;
    return true;
  }
  std::deque<NavSolution>& h = history_[i];
  std::uint32_t keep = 0;
  for (const FaultSpec& f : faults_) {
    if (f.kind == FaultKind::kNavDelay && f.vehicle == i) keep = std::max(keep, f.steps);
  }
  h.push_back(sample);
  while (h.size() > keep + 1) h.pop_front();

  NavSolution nav = sample;
  bool deliver = !bus_off(i, t);
  bool altered = false;
  bool frozen = false;
  for (std::size_t n = 0; n < faults_.size(); ++n) {
    const FaultSpec& f = faults_[n];
    if (f.vehicle != i || !f.active(t)) continue;
    switch (f.kind) {
      case FaultKind::kNavDropout:
        deliver = false;
        break;
      case FaultKind::kNavFrozen:
        if (!frozen_valid_[i]) {
          frozen_[i] = nav;
          frozen_valid_[i] = true;
        }
        nav.eta = frozen_[i].eta;
        nav.nu = frozen_[i].nu;
        frozen = true;
        altered = true;
        break;
      case FaultKind::kNavNan:
        nav.eta.setConstant(std::numeric_limits<real_t>::quiet_NaN());
        nav.nu.setConstant(std::numeric_limits<real_t>::quiet_NaN());
        altered = true;
        break;
      case FaultKind::kNavJump:
        if (step_index(t - f.start, nav_period_) % f.every == 0) {
          nav.eta += f.magnitude.cast<real_t>();
          altered = true;
        }
        break;
      case FaultKind::kNavBias:
        nav.eta += f.magnitude.cast<real_t>();
        altered = true;
        break;
      case FaultKind::kNavDelay: {
        // The sample of `steps` periods ago, as it was then (its own stamp).
        const std::size_t back = std::min<std::size_t>(f.steps, h.size() - 1);
        nav = h[h.size() - 1 - back];
        altered = true;
        break;
      }
      default:
        break;
    }
  }
  if (!frozen) frozen_valid_[i] = false;
  if (!deliver) {
    ++counts_.nav_withheld;
    return false;
  }
  if (altered) ++counts_.nav_altered;
  *out = nav;
  return true;
}

FaultPlan::BroadcastFate FaultPlan::peek_broadcast(std::size_t i, double t) const {
  BroadcastFate fate;
  if (bus_off(i, t)) {
    fate.copies = 0;
    return fate;
  }
  const std::uint64_t k = step_index(t, control_period_);
  for (std::size_t n = 0; n < faults_.size(); ++n) {
    const FaultSpec& f = faults_[n];
    if (f.vehicle != i || !f.active(t)) continue;
    switch (f.kind) {
      case FaultKind::kBroadcastLoss: {
        // Lost if a burst started at one of the last `burst` steps inside the window.
        const std::uint64_t first = step_index(f.start, control_period_);
        for (std::uint32_t b = 0; b < f.burst && k >= first + b; ++b) {
          if (uniform_at(seed_, n, i, k - b) < f.probability) fate.copies = 0;
        }
        break;
      }
      case FaultKind::kBroadcastDelay:
        fate.delay = std::max(fate.delay, f.steps);
        break;
      case FaultKind::kBroadcastDuplicate:
        if (fate.copies > 0) fate.copies = 2;
        break;
      case FaultKind::kBroadcastReorder:
        // The window's first broadcast, third, ...: each goes out after the one that follows.
        if ((k - step_index(f.start, control_period_)) % 2 == 0) fate.after_next = true;
        break;
      default:
        break;
    }
  }
  return fate;
}

FaultPlan::BroadcastFate FaultPlan::broadcast(std::size_t i, double t) {
  const BroadcastFate fate = peek_broadcast(i, t);
  if (fate.copies == 0) {
    ++counts_.broadcasts_lost;
  } else {
    if (fate.copies > 1) ++counts_.broadcasts_duplicated;
    if (fate.delay > 0) ++counts_.broadcasts_delayed;
    if (fate.after_next) ++counts_.broadcasts_reordered;
  }
  return fate;
}

FaultPlan::Vec5 FaultPlan::thrust(std::size_t i, double t, const Vec5& tau) {
  if (faults_.empty()) return tau;
  if (bus_off(i, t)) {
    if (!tau.isZero(0.0)) ++counts_.commands_lost;
    return Vec5::Zero();
  }
  Vec5 out = tau;
  bool faulty = false;
  for (const FaultSpec& f : faults_) {
    if (f.vehicle != i || !f.active(t)) continue;
    if (f.kind == FaultKind::kThrusterStuck) {
      out[f.axis] = f.value;
      faulty = true;
    } else if (f.kind == FaultKind::kThrusterWeak) {
      out[f.axis] *= f.scale;
      faulty = true;
    }
  }
  if (faulty) ++counts_.thruster_steps;
  return out;
}

std::uint16_t FaultPlan::solver_caps(std::size_t i, double t) {
  std::uint16_t caps = 0;
  for (const FaultSpec& f : faults_) {
    if (f.kind == FaultKind::kSolverCaps && f.vehicle == i && f.active(t)) {
      caps = caps == 0 ? f.iterations : std::min(caps, f.iterations);
    }
  }
  if (caps > 0) ++counts_.capped_steps;
  return caps;
}

bool FaultPlan::step_overrun(std::size_t i, double t) {
  for (const FaultSpec& f : faults_) {
    if (f.kind == FaultKind::kStepOverrun && f.vehicle == i && f.active(t) &&
        step_index(t - f.start, control_period_) % f.every == 0) {
      ++counts_.overrun_steps;
      return true;
    }
  }
  return false;
}

NodeState FaultPlan::node(std::size_t i, double t) const {
  NodeState st = NodeState::kRunning;
  for (const FaultSpec& f : faults_) {
    if (f.vehicle != i || !f.active(t)) continue;
    if (f.kind == FaultKind::kNodeKill ||
        (f.kind == FaultKind::kNodeStop && t >= f.start + f.grace - 1e-9)) {
      return NodeState::kKilled;
    }
    if (f.kind == FaultKind::kNodeStop) st = NodeState::kStopped;
  }
  return st;
}

bool FaultPlan::has_node_faults() const {
  for (const FaultSpec& f : faults_) {
    if (f.kind == FaultKind::kNodeKill || f.kind == FaultKind::kNodeStop) return true;
  }
  return false;
}

}  // namespace auv::sim
