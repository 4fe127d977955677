// libFuzzer target: multi-frame reassembly of valid transfers under a fuzzer-chosen delivery
// schedule. Oracle: every transfer the Reassembler completes is exactly one that was sent on
// that CAN id (payload, then only zero padding), each at most once and in the order sent;
// everything else is rejected. A failed oracle aborts (a finding).
//
// The schedule is what a CAN bus does to frames: transfers of up to four senders (CAN ids)
// interleave frame by frame, each id's frames in order; a frame may arrive twice in a row (a
// retransmission after an error frame), a transfer's first or last frame may be lost, a
// whole transfer may be lost, and time may jump past the transfer timeout. A frame lost in
// the middle of a transfer is not scheduled by default: the toggle bit then sees the next
// frame as a repeat, so only the CRC-16 stands between the receiver and a corrupted payload
// (residual 2^-16) and the fuzzer finds such payloads quickly (docs/protocol.md). Set
// AUV_FUZZ_ANY_LOSS=1 to schedule them too and see it.
//
// Input: 1 byte mode/senders, then per transfer 1 byte sender + 2 bytes length + payload,
// then the schedule (1 byte per event). Built by CMake with -DAUV_BUILD_FUZZ=ON.
#include <fuzzer/FuzzedDataProvider.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "firmware/protocol/transfer.hpp"

namespace {

using namespace auv::can;

bool g_any_loss = false;

constexpr std::size_t kMaxTransfers = 8;

// One transfer as sent. Fixed-size and kept in a static pool: allocating and zeroing the
// frames of eight transfers per input cost about a third of the run time under ASan.
struct Sent {
  std::array<std::uint8_t, kMaxPayloadBytes> payload;
  std::size_t size;
  std::array<CanFrame, kMaxFramesPerTransfer> frames;
  std::size_t n_frames;
};

struct Sender {
  std::uint16_t id = 0;
  std::array<const Sent*, kMaxTransfers> transfers{};
  std::size_t n_transfers = 0;
  std::size_t next_transfer = 0, next_frame = 0;  // the next frame to put on the bus
  long last_delivered = -1;                       // index of the last completed transfer
  bool last_lost = false;                         // the previous frame of this id was lost
  bool done() const { return next_transfer >= n_transfers; }
};

std::array<Sent, kMaxTransfers> g_sent;

[[noreturn]] void finding(const char* what, std::size_t sender, std::size_t transfer) {
  std::fprintf(stderr, "reassembly oracle: %s (sender %zu, transfer %zu)\n", what, sender,
               transfer);
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* e = std::getenv("AUV_FUZZ_ANY_LOSS");
  g_any_loss = e != nullptr && e[0] == '1';
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  static Reassembler rx;
  rx.reset();
  const FrameMode mode = in.ConsumeBool() ? FrameMode::kClassic : FrameMode::kFd;
  const std::size_t n_senders = in.ConsumeIntegralInRange<std::size_t>(1, 4);
  std::array<Sender, 4> senders;
  static const std::uint16_t kIds[4] = {0x120, 0x121, 0x7FF, 0x000};
  for (std::size_t k = 0; k < n_senders; ++k) senders[k].id = kIds[k];

  const std::size_t n_transfers = in.ConsumeIntegralInRange<std::size_t>(1, kMaxTransfers);
  std::array<std::uint8_t, 4> tid{};
  for (std::size_t j = 0; j < n_transfers; ++j) {
    Sender& s = senders[in.ConsumeIntegralInRange<std::size_t>(0, n_senders - 1)];
    Sent& t = g_sent[j];
    const std::size_t n = in.ConsumeIntegralInRange<std::size_t>(0, kMaxPayloadBytes);
    t.size = n;
    for (std::size_t b = in.ConsumeData(t.payload.data(), n); b < n; ++b) {
      t.payload[b] = static_cast<std::uint8_t>(b);
    }
    const std::size_t k = static_cast<std::size_t>(&s - senders.data());
    t.n_frames =
        make_frames(s.id, tid[k]++, mode, t.payload.data(), n, t.frames.data(), t.frames.size());
    if (t.n_frames == 0) std::abort();  // every payload up to kMaxPayloadBytes must fit
    s.transfers[s.n_transfers++] = &t;
  }

  std::uint64_t now = 1000000;
  for (int guard = 0; guard < 4096; ++guard) {
    std::size_t live = 0;
    for (std::size_t k = 0; k < n_senders; ++k) live += senders[k].done() ? 0 : 1;
    if (live == 0) break;
    const std::uint8_t ev = in.remaining_bytes() > 0 ? in.ConsumeIntegral<std::uint8_t>() : 0;
    // The (ev & 3)-th sender that still has frames.
    std::size_t pick = ev & 3u, k = 0;
    for (;; k = (k + 1) % n_senders) {
      if (senders[k].done()) continue;
      if (pick == 0) break;
      --pick;
    }
    Sender& s = senders[k];
    const Sent& t = *s.transfers[s.next_transfer];
    const CanFrame& f = t.frames[s.next_frame];
    const bool first = s.next_frame == 0, last = s.next_frame + 1 == t.n_frames;
    const unsigned action = ev >> 2;  // 0..63
    now += 50;
    bool deliver = true, twice = false, skip_transfer = false;
    if (action == 60) {
      now += Reassembler::kTimeoutUs + 1;  // a pause longer than the transfer timeout
    } else if (action == 61) {
      twice = true;
    } else if (action == 62 && !s.last_lost && (first || last || g_any_loss)) {
      deliver = false;  // this frame is lost
    } else if (action == 63 && first) {
      skip_transfer = true;  // the whole transfer is lost
    }
    if (skip_transfer) {
      ++s.next_transfer;
      s.next_frame = 0;
      continue;
    }
    for (int rep = 0; deliver && rep < (twice ? 2 : 1); ++rep) {
      DropReason why = DropReason::kCount;
      const Reassembler::Result r = rx.accept(f, now, &why);
      if (r != Reassembler::Result::kComplete) continue;
      // Completed: must be this transfer, never before delivered, payload then zeros.
      if (!last) finding("completed on a frame that is not a transfer's last", k, s.next_transfer);
      if (static_cast<long>(s.next_transfer) <= s.last_delivered) {
        finding("a transfer delivered twice", k, s.next_transfer);
      }
      const std::size_t n = t.size;
      if (rx.payload_size() < n || rx.payload_size() > n + kFdMaxLen) {
        finding("delivered payload of the wrong size", k, s.next_transfer);
      }
      for (std::size_t b = 0; b < rx.payload_size(); ++b) {
        const std::uint8_t want = b < n ? t.payload[b] : 0;
        if (rx.payload()[b] != want)
          finding("delivered payload differs from sent", k, s.next_transfer);
      }
      s.last_delivered = static_cast<long>(s.next_transfer);
      // The decoder commits a transfer id once its payload decoded; these payloads are the
      // ones sent, so commit as it would (an uncommitted id lets a repeat through).
      rx.commit();
    }
    s.last_lost = !deliver;
    if (++s.next_frame == t.n_frames) {
      ++s.next_transfer;
      s.next_frame = 0;
    }
  }
  return 0;
}
