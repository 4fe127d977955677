// The Linux vehicle loop's real-time pieces: absolute-deadline schedule and its overrun policy
// (on an injected clock: deterministic), scheduling errors, SIGTERM in a child process, the
// systemd notification protocol against a test socket, and the configuration file reader.
#include <fcntl.h>
#include <linux/capability.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "firmware/linux/can_interface_check.hpp"
#include "firmware/linux/config_file.hpp"
#include "firmware/linux/rt_loop.hpp"
#include "firmware/linux/sd_notify.hpp"
#include "firmware/linux/stop_signal.hpp"

using namespace auv;
using namespace auv::rt;

namespace {

// A clock that only moves when told: sleep_until jumps to the deadline (if ahead), and a step
// advances it by the step's duration.
struct FakeClock {
  std::uint64_t* t;
  std::uint64_t now() const { return *t; }
  bool sleep_until(std::uint64_t d) const {
    if (d > *t) *t = d;
    return true;
  }
};

// Everything a child process wrote to the pipe until it closed it.
std::string read_all(int fd) {
  std::string s;
  char buf[256];
  for (;;) {
    const ssize_t n = read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    s.append(buf, static_cast<std::size_t>(n));
  }
  return s;
}

std::string receive(int fd) {
  char buf[256];
  const ssize_t n = recv(fd, buf, sizeof buf, MSG_DONTWAIT);
  return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string("(nothing)");
}

}  // namespace

TEST_CASE("rt: on-time steps run on the absolute grid start + k h, no overrun") {
  PeriodicSchedule s(1000, 100);
  for (int k = 0; k < 5; ++k) {
    REQUIRE(s.deadline() == 1000u + 100u * static_cast<unsigned>(k));
    REQUIRE(s.complete(s.deadline() + 99) == 0);  // ends 1 ns before the next period
  }
  REQUIRE(s.complete(s.deadline() + 100) == 0);  // ending exactly on the boundary is on time
  REQUIRE(s.stats().steps == 6);
  REQUIRE(s.stats().overruns == 0);
  REQUIRE(s.stats().missed_periods == 0);
}

TEST_CASE("rt: a slow step is counted once and the loop skips to the next boundary") {
  std::uint64_t t = 0;
  const FakeClock clock{&t};
  const std::uint64_t h = 100000000;  // 100 ms
  // Step 3 (0-based 2) takes 2.5 periods, every other step 1 ms.
  std::vector<std::uint64_t> deadlines;
  std::vector<std::uint64_t> late;
  int idle = 0;
  const volatile int stop = 0;
  const LoopStats stats = run_periodic(
      clock, h, &stop,
      [&](std::uint64_t d) {
        deadlines.push_back(d);
        t += deadlines.size() == 3 ? 5 * h / 2 : 1000000;
        return deadlines.size() < 6;
      },
      [&](std::uint64_t skipped) { late.push_back(skipped); }, [&] { ++idle; });
  const std::uint64_t t0 = deadlines[0];
  REQUIRE(t0 == h);  // first step one period after start
  // Steps 0, 1, 2 on the grid; step 2 ends at t0 + 2h + 2.5h = t0 + 4.5h: the boundaries
  // t0 + 3h and t0 + 4h are skipped, the next step runs at t0 + 5h, then on the grid again.
  REQUIRE(deadlines ==
          std::vector<std::uint64_t>{t0, t0 + h, t0 + 2 * h, t0 + 5 * h, t0 + 6 * h, t0 + 7 * h});
  REQUIRE(late == std::vector<std::uint64_t>{2});
  REQUIRE(stats.steps == 5);  // the sixth step asked to stop before completing
  REQUIRE(stats.overruns == 1);
  REQUIRE(stats.missed_periods == 2);
  REQUIRE(stats.max_lateness_ns == 3 * h / 2);  // ended 1.5 h after its successor's deadline
  REQUIRE(idle == 5);
}

TEST_CASE("rt: the loop does not start when the stop flag is already set") {
  std::uint64_t t = 0;
  const FakeClock clock{&t};
  const volatile int stop = 1;
  int steps = 0;
  run_periodic(
      clock, 1000, &stop, [&](std::uint64_t) { return ++steps > 0; }, [](std::uint64_t) {}, [] {});
  REQUIRE(steps == 0);
}

TEST_CASE("rt: scheduling settings that cannot be applied give a clear error") {
  char msg[256];
  REQUIRE(apply_realtime(RtSettings{}, msg, sizeof msg));  // nothing asked: nothing to fail
  RtSettings bad_cpu;
  bad_cpu.cpu = 1023;
  REQUIRE_FALSE(apply_realtime(bad_cpu, msg, sizeof msg));
  const long cpus = sysconf(_SC_NPROCESSORS_CONF);
  REQUIRE(std::string(msg) == "realtime.cpu: CPU 1023 does not exist (this machine has CPUs 0 to " +
                                  std::to_string(cpus - 1) + ")");

  // SCHED_FIFO without the right to it: a child drops every capability and its RLIMIT_RTPRIO.
  int fds[2];
  REQUIRE(pipe(fds) == 0);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    close(fds[0]);
    rlimit zero{0, 0};
    setrlimit(RLIMIT_RTPRIO, &zero);
    __user_cap_header_struct header{_LINUX_CAPABILITY_VERSION_3, 0};
    __user_cap_data_struct data[2] = {};
    syscall(SYS_capset, &header, data);
    RtSettings fifo;
    fifo.priority = 50;
    char m[256];
    const bool ok = apply_realtime(fifo, m, sizeof m);
    const std::string out = ok ? std::string("applied") : std::string(m);
    (void)!write(fds[1], out.data(), out.size());
    _exit(0);
  }
  close(fds[1]);
  const std::string out = read_all(fds[0]);
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  REQUIRE(out ==
          "realtime.priority: SCHED_FIFO priority 50 refused: Operation not permitted (needs "
          "CAP_SYS_NICE or RLIMIT_RTPRIO >= 50: LimitRTPRIO= in the unit; set priority = 0 for "
          "normal scheduling)");
}

TEST_CASE("rt: SIGTERM stops the loop, which sends a zero command and exits cleanly") {
  int fds[2];
  REQUIRE(pipe(fds) == 0);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    close(fds[0]);
    char msg[128];
    if (!install_stop_handlers(msg, sizeof msg)) _exit(3);
    int steps = 0;
    run_periodic(
        MonotonicClockNs{}, 5000000, stop_flag(),
        [&](std::uint64_t) {
          if (++steps == 1) (void)!write(fds[1], "running\n", 8);
          return true;
        },
        [](std::uint64_t) {}, [] {});
    // What the vehicle loop does on the way out: a zero force command, then exit 0.
    const std::string out =
        "zero command sent after signal " + std::to_string(stop_signal()) + "\n";
    (void)!write(fds[1], out.data(), out.size());
    _exit(0);
  }
  close(fds[1]);
  char first[8];
  std::size_t got = 0;
  while (got < sizeof first) {
    const ssize_t n = read(fds[0], first + got, sizeof first - got);
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  REQUIRE(std::string(first, got) == "running\n");  // the loop is stepping
  REQUIRE(kill(pid, SIGTERM) == 0);
  const std::string rest = read_all(fds[0]);
  close(fds[0]);
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  REQUIRE(rest == "zero command sent after signal " + std::to_string(SIGTERM) + "\n");
}

TEST_CASE("rt: sd_notify speaks systemd's protocol to $NOTIFY_SOCKET, watchdog at half interval") {
  for (const bool abstract : {false, true}) {
    const std::string name =
        std::string(abstract ? "@" : "/tmp/") + "auv_test_notify_" + std::to_string(getpid());
    const int srv = socket(AF_UNIX, SOCK_DGRAM, 0);
    REQUIRE(srv >= 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::memcpy(addr.sun_path, name.data(), name.size());
    if (abstract) addr.sun_path[0] = '\0';
    if (!abstract) unlink(name.c_str());
    REQUIRE(bind(srv, reinterpret_cast<sockaddr*>(&addr),
                 static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name.size())) == 0);
    setenv("NOTIFY_SOCKET", name.c_str(), 1);
    setenv("WATCHDOG_USEC", "1000000", 1);
    setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
    {
      SdNotifier n;
      char msg[256];
      REQUIRE(n.open_from_environment(msg, sizeof msg));
      REQUIRE(n.active());
      REQUIRE(n.watchdog_enabled());
      REQUIRE(n.watchdog_usec() == 1000000);
      REQUIRE(n.ready());
      REQUIRE(receive(srv) == "READY=1");
      REQUIRE(n.kick_watchdog(10000000));
      REQUIRE(receive(srv) == "WATCHDOG=1");
      REQUIRE(n.kick_watchdog(10499999));  // less than half the interval later: no kick
      REQUIRE(receive(srv) == "(nothing)");
      REQUIRE(n.kick_watchdog(10500000));
      REQUIRE(receive(srv) == "WATCHDOG=1");
      REQUIRE(n.watchdog_kicks() == 2);
      REQUIRE(n.notify("STATUS=vehicle 1 run"));
      REQUIRE(receive(srv) == "STATUS=vehicle 1 run");
      REQUIRE(n.stopping());
      REQUIRE(receive(srv) == "STOPPING=1");
    }
    close(srv);
    if (!abstract) unlink(name.c_str());
  }
  char msg[256];
  {
    // The watchdog belongs to another process: not ours to kick.
    setenv("WATCHDOG_PID", "1", 1);
    SdNotifier n;
    REQUIRE(n.open_from_environment(msg, sizeof msg));
    REQUIRE_FALSE(n.watchdog_enabled());
  }
  {
    setenv("WATCHDOG_USEC", "soon", 1);
    SdNotifier n;
    REQUIRE_FALSE(n.open_from_environment(msg, sizeof msg));
    REQUIRE(std::string(msg) == "WATCHDOG_USEC: expected a positive integer, got \"soon\"");
  }
  {
    unsetenv("WATCHDOG_USEC");
    setenv("NOTIFY_SOCKET", "relative/path", 1);
    SdNotifier n;
    REQUIRE_FALSE(n.open_from_environment(msg, sizeof msg));
    REQUIRE(std::string(msg) ==
            "NOTIFY_SOCKET: expected an absolute socket path or @name shorter than 108 bytes, got "
            "\"relative/path\"");
  }
  {
    // Not started by systemd: inactive, and every call succeeds as a no-op.
    unsetenv("NOTIFY_SOCKET");
    unsetenv("WATCHDOG_PID");
    SdNotifier n;
    REQUIRE(n.open_from_environment(msg, sizeof msg));
    REQUIRE_FALSE(n.active());
    REQUIRE(n.ready());
    REQUIRE(n.kick_watchdog(0));
    REQUIRE(n.watchdog_kicks() == 0);
  }
}

TEST_CASE("rt: the configuration file reader names the file for a missing or bad file") {
  config::VehicleConfig c;
  config::ConfigError e;
  REQUIRE_FALSE(config::load_vehicle_config("/nonexistent/vehicle.toml", &c, &e));
  REQUIRE(std::string(e.message) ==
          "/nonexistent/vehicle.toml: cannot open: No such file or directory");
  REQUIRE_FALSE(config::load_vehicle_config("/tmp", &c, &e));
  REQUIRE(std::string(e.message) == "/tmp: not a regular file");
  const std::string path = "/tmp/auv_test_vehicle_" + std::to_string(getpid()) + ".toml";
  {
    const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    REQUIRE(fd >= 0);
    const std::string text = "[vehicle]\nnumber = 2\n[can]\nbitrate = 5\n";
    REQUIRE(write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()));
    close(fd);
  }
  REQUIRE_FALSE(config::load_vehicle_config(path.c_str(), &c, &e));
  REQUIRE(std::string(e.message) ==
          path + ":4: field 'can.bitrate': expected an integer in [10000, 1000000], got 5");
  {
    const int fd = open(path.c_str(), O_WRONLY | O_TRUNC);
    const std::string text = "[vehicle]\nnumber = 2\n";
    REQUIRE(write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()));
    close(fd);
  }
  REQUIRE(config::load_vehicle_config(path.c_str(), &c, &e));
  REQUIRE(c.vehicle_number == 2);
  REQUIRE(c.app.controller.vehicle_index == 1);
  unlink(path.c_str());
}

TEST_CASE("rt: a missing or non-CAN interface is refused at start-up with what to do") {
  char msg[256];
  config::CanSettings can;
  std::strcpy(can.interface, "nosuchcan7");
  REQUIRE_FALSE(config::check_can_interface(can, msg, sizeof msg));
  REQUIRE(std::string(msg) ==
          "can.interface: no interface 'nosuchcan7' on this machine (a CAN controller and its "
          "driver are needed; see ip link)");
  std::strcpy(can.interface, "lo");  // exists and is up, but is not CAN
  REQUIRE_FALSE(config::check_can_interface(can, msg, sizeof msg));
  REQUIRE(std::string(msg) == "can.interface: 'lo' is not a CAN interface");
}
