#include "sim_host/can_sil/host_bus.hpp"

#include <stdexcept>

#include "hal/linux/hub_bus.hpp"
#include "hal/linux/linux_clock.hpp"
#include "hal/linux/socketcan_bus.hpp"

namespace auv::sim {
namespace {

template <class Backend>
class Owning final : public HostBus {
 public:
  Backend backend;
  hal::SendResult send(const can::CanFrame& f, std::uint64_t deadline_us) override {
    return backend.send(f, deadline_us);
  }
  hal::RecvResult receive(can::CanFrame* f, std::uint64_t deadline_us) override {
    return backend.receive(f, deadline_us);
  }
  hal::BusStats stats() const override { return backend.stats(); }
};

}  // namespace

std::unique_ptr<HostBus> open_host_bus(const std::string& spec, bool fd_frames) {
  const std::size_t colon = spec.find(':');
  const std::string kind = colon == std::string::npos ? "socketcan" : spec.substr(0, colon);
  const std::string name = colon == std::string::npos ? spec : spec.substr(colon + 1);
  if (kind == "socketcan") {
    auto b = std::make_unique<Owning<hal::SocketCanBus>>();
    if (!b->backend.open(name, fd_frames)) throw std::runtime_error(b->backend.error());
    return b;
  }
  if (kind == "hub") {
    auto b = std::make_unique<Owning<hal::HubBus>>();
    if (!b->backend.open(name, hal::MonotonicClock{}.now_us() + 5000000))
      throw std::runtime_error(b->backend.error());
    return b;
  }
  throw std::runtime_error("unknown bus '" + spec + "' (expected socketcan:IFACE or hub:NAME)");
}

}  // namespace auv::sim
