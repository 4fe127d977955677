// The vehicle firmware processes (auv_fw) of a multi-process CAN SIL, owned by the simulator so
// that it can inject node faults (stop, continue, kill, restart) and deal with a firmware that
// dies or hangs on its own. Every wait here is bounded: a process that does not react to a
// signal within its deadline is SIGKILLed, and one that survives even that is reported.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <string>
#include <vector>

namespace auv::sim {

class FirmwareProcesses {
 public:
  // argv[i]: the command line of vehicle i's firmware (argv[i][0] the program).
  explicit FirmwareProcesses(std::vector<std::vector<std::string>> argv);
  // Kills (SIGKILL) and reaps whatever is still running.
  ~FirmwareProcesses();
  FirmwareProcesses(const FirmwareProcesses&) = delete;
  FirmwareProcesses& operator=(const FirmwareProcesses&) = delete;

  std::size_t size() const { return argv_.size(); }
  // Starts vehicle i's firmware (again). False (and why in *error) if it cannot be started.
  bool start(std::size_t i, std::string* error);
  // SIGSTOP, then waits (at most timeout_s) until the process is stopped. False if it did not
  // stop (it may have exited).
  bool stop(std::size_t i, double timeout_s);
  // SIGCONT.
  void resume(std::size_t i);
  // SIGKILL and reap (bounded). Nothing happens if the process is not running.
  void kill(std::size_t i);
  // True while vehicle i's process exists (not exited); reaps it if it exited, recording how.
  bool running(std::size_t i);
  // How the last process of vehicle i ended ("exit 0", "signal 9", "killed by the simulator").
  const std::string& how_ended(std::size_t i) const { return how_[i]; }
  // End of run: waits at most timeout_s for every running process to exit by itself, then
  // SIGKILLs the rest. Returns the vehicles (0-based) whose process did not exit with status 0
  // by itself (processes the simulator killed on purpose are not counted).
  std::vector<std::size_t> finish(double timeout_s);

 private:
  bool reap(std::size_t i, bool bounded, unsigned long long until_us);  // true: reaped

  std::vector<std::vector<std::string>> argv_;
  std::vector<pid_t> pid_;
  std::vector<std::string> how_;
};

}  // namespace auv::sim
