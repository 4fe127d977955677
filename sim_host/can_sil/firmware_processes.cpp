#include "sim_host/can_sil/firmware_processes.hpp"

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cstring>

extern char** environ;

namespace auv::sim {
namespace {

unsigned long long mono_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<unsigned long long>(ts.tv_sec) * 1000000ull +
         static_cast<unsigned long long>(ts.tv_nsec) / 1000ull;
}

std::string describe(int status) {
  if (WIFEXITED(status)) return "exit " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "signal " + std::to_string(WTERMSIG(status));
  return "ended";
}

}  // namespace

FirmwareProcesses::FirmwareProcesses(std::vector<std::vector<std::string>> argv)
    : argv_(std::move(argv)), pid_(argv_.size(), 0), how_(argv_.size()) {}

FirmwareProcesses::~FirmwareProcesses() {
  for (std::size_t i = 0; i < pid_.size(); ++i) kill(i);
}

bool FirmwareProcesses::start(std::size_t i, std::string* error) {
  if (running(i)) kill(i);
  std::vector<std::string> args = argv_[i];
  std::vector<char*> argv_c;
  for (std::string& a : args) argv_c.push_back(a.data());
  argv_c.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, args[0].c_str(), nullptr, nullptr, argv_c.data(), environ);
  if (rc != 0) {
    *error = "cannot start " + args[0] + ": " + std::strerror(rc);
    return false;
  }
  pid_[i] = pid;
  how_[i].clear();
  return true;
}

bool FirmwareProcesses::reap(std::size_t i, bool bounded, unsigned long long until_us) {
  for (;;) {
    int status = 0;
    const pid_t r = waitpid(pid_[i], &status, WNOHANG);
    if (r == pid_[i]) {
      if (how_[i].empty()) how_[i] = describe(status);
      pid_[i] = 0;
      return true;
    }
    if (r < 0) {  // not our child any more (should not happen): forget it
      if (how_[i].empty()) how_[i] = "lost";
      pid_[i] = 0;
      return true;
    }
    if (!bounded || mono_us() >= until_us) return false;
    usleep(2000);
  }
}

bool FirmwareProcesses::running(std::size_t i) {
  if (pid_[i] <= 0) return false;
  return !reap(i, false, 0);
}

bool FirmwareProcesses::stop(std::size_t i, double timeout_s) {
  if (!running(i)) return false;
  ::kill(pid_[i], SIGSTOP);
  const unsigned long long until = mono_us() + static_cast<unsigned long long>(timeout_s * 1e6);
  for (;;) {
    int status = 0;
    const pid_t r = waitpid(pid_[i], &status, WNOHANG | WUNTRACED);
    if (r == pid_[i]) {
      if (WIFSTOPPED(status)) return true;
      how_[i] = describe(status);
      pid_[i] = 0;
      return false;
    }
    if (r < 0 || mono_us() >= until) return false;
    usleep(500);
  }
}

void FirmwareProcesses::resume(std::size_t i) {
  if (pid_[i] > 0) ::kill(pid_[i], SIGCONT);
}

void FirmwareProcesses::kill(std::size_t i) {
  if (pid_[i] <= 0) return;
  if (reap(i, false, 0)) return;  // already gone by itself
  how_[i] = "killed by the simulator";
  ::kill(pid_[i], SIGKILL);
  if (!reap(i, true, mono_us() + 2000000)) pid_[i] = 0;  // unkillable: nothing more to do
}

std::vector<std::size_t> FirmwareProcesses::finish(double timeout_s) {
  const unsigned long long until = mono_us() + static_cast<unsigned long long>(timeout_s * 1e6);
  std::vector<std::size_t> failed;
  for (std::size_t i = 0; i < pid_.size(); ++i) {
    const bool was_running = pid_[i] > 0;
    if (was_running && !reap(i, true, until)) {
      kill(i);
      how_[i] = "did not exit: killed by the simulator";
    }
    if (was_running && how_[i] != "exit 0") failed.push_back(i);
  }
  return failed;
}

}  // namespace auv::sim
