// systemd's service notification protocol, spoken directly (no libsystemd): datagrams such as
// "READY=1", "WATCHDOG=1", "STOPPING=1", "STATUS=..." to the AF_UNIX socket named by
// $NOTIFY_SOCKET (a path, or '@' for the abstract namespace).
//
// Watchdog: with WatchdogSec= in the unit, systemd sets $WATCHDOG_USEC (and $WATCHDOG_PID); the
// service must send WATCHDOG=1 more often than that or systemd kills and restarts it. The
// vehicle loop kicks only after a completed control step, at half the interval, so a hung step
// or a stuck loop (not only a dead process) ends in a restart.
#pragma once

#include <cstddef>
#include <cstdint>

namespace auv::rt {

class SdNotifier {
 public:
  SdNotifier() = default;
  ~SdNotifier();
  SdNotifier(const SdNotifier&) = delete;
  SdNotifier& operator=(const SdNotifier&) = delete;

  // Reads $NOTIFY_SOCKET, $WATCHDOG_USEC and $WATCHDOG_PID. Without $NOTIFY_SOCKET (not run by
  // systemd, or Type=simple) the notifier is inactive and every call below is a no-op that
  // succeeds. Returns false (reason in msg) for a malformed variable or a socket error.
  bool open_from_environment(char* msg, std::size_t size);
  // Opens a given socket address ("/path" or "@abstract"); for tests and tools.
  bool open(const char* address, char* msg, std::size_t size);

  bool active() const { return fd_ >= 0; }
  // Sends one state string (e.g. "READY=1\nSTATUS=running"). False if the send failed.
  bool notify(const char* state);
  bool ready() { return notify("READY=1"); }
  bool stopping() { return notify("STOPPING=1"); }

  // Watchdog: enabled when $WATCHDOG_USEC was set for this process.
  bool watchdog_enabled() const { return watchdog_usec_ > 0; }
  std::uint64_t watchdog_usec() const { return watchdog_usec_; }
  // Sends WATCHDOG=1 if half the interval has passed since the last kick (now in us).
  bool kick_watchdog(std::uint64_t now_us);
  std::uint64_t watchdog_kicks() const { return kicks_; }

 private:
  int fd_ = -1;
  char address_[108] = {};
  std::size_t address_len_ = 0;
  std::uint64_t watchdog_usec_ = 0;
  std::uint64_t last_kick_us_ = 0;
  bool kicked_ = false;
  std::uint64_t kicks_ = 0;
};

}  // namespace auv::rt
