#pragma once
// The stream parser (docs/mavlink.md): bytes in, checked MAVLink 2 frames out, in order. It
// never throws, never allocates, and drops what it cannot check, counting why:
// - a byte that starts no frame is garbage, and so is the magic of a candidate that fails a
//   check; the search then restarts at the byte after that magic, so a frame hidden inside a
//   corrupted one is still found;
// - a candidate fails on unknown incompatibility flags, an id outside the common message set
//   (without its CRC_EXTRA its checksum cannot be checked), a payload longer than the
//   message's, or its checksum;
// - a frame of a common message coni does not decode (SYS_STATUS, ALTITUDE, ...) whose checksum
//   holds is skipped whole and counted as other: it is not handed out;
// - a signed frame (incompatibility flag 0x01) whose checksum holds is skipped whole, signature
//   included, and counted as unsupported: coni does not verify signatures, and accepting one
//   unverified would defeat the signing;
// - a MAVLink 1 frame (0xFE) of a common id whose checksum holds is counted and skipped whole.
// Every fed byte is counted once:
//   bytes == frame_bytes + other_bytes + skipped_bytes + garbage_bytes + pending().
#include <cstddef>
#include <cstdint>
#include <span>

#include "coni/mavlink/codec.hpp"

namespace coni::mavlink {

struct ParserStats {
  std::uint64_t bytes = 0;             // fed
  std::uint64_t frames = 0;            // handed out
  std::uint64_t frame_bytes = 0;       // theirs
  std::uint64_t other_frames = 0;      // checked frames of common messages coni does not decode
  std::uint64_t other_bytes = 0;       // theirs
  std::uint64_t skipped_bytes = 0;     // of checked frames not handed out (signed, MAVLink 1)
  std::uint64_t garbage_bytes = 0;
  std::uint64_t bad_checksum = 0;      // candidates refused, by reason
  std::uint64_t unknown_message_id = 0;  // outside the common message set
  std::uint64_t bad_length = 0;
  std::uint64_t unsupported_incompat_flags = 0;  // signed frames and unknown flags
  std::uint64_t mavlink1_frames = 0;
  // Per (system, component), over every checked frame: times the sequence did not follow the
  // last one, and the sequence numbers jumped over (mod 256). Senders beyond kMaxSenders are
  // not followed; their frames are counted here.
  std::uint64_t sequence_gaps = 0;
  std::uint64_t sequence_missed = 0;
  std::uint64_t untracked_sender_frames = 0;
};

class Parser {
 public:
  static constexpr std::size_t kMaxSenders = 16;

  // Feeds bytes; on_frame(const Frame&) is called for each checked frame, before feed returns.
  template <class OnFrame>
  void feed(std::span<const std::uint8_t> bytes, OnFrame&& on_frame) {
    for (const std::uint8_t byte : bytes) {
      push(byte);
      while (const Frame* frame = next()) on_frame(*frame);
    }
  }

  const ParserStats& stats() const { return stats_; }
  std::size_t pending() const { return size_; }  // bytes of an incomplete candidate

 private:
  static constexpr std::size_t kCapacity = kMaxFrameBytes + kSignatureBytes;
  struct Sender {
    std::uint8_t system_id, component_id, last_sequence;
  };

  void push(std::uint8_t byte);
  const Frame* next();  // the next frame in what is buffered, or nullptr when more is needed
  void drop(std::size_t count);
  void followSequence(std::uint8_t system_id, std::uint8_t component_id, std::uint8_t sequence);

  std::uint8_t buffer_[kCapacity] = {};
  std::size_t size_ = 0;
  Frame frame_;
  Sender senders_[kMaxSenders] = {};
  std::size_t sender_count_ = 0;
  ParserStats stats_;
};

}  // namespace coni::mavlink
