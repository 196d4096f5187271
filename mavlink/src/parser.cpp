#include "coni/mavlink/parser.hpp"

#include <cstring>

namespace coni::mavlink {
namespace {

bool checksumHolds(const std::uint8_t* frame, std::size_t after_magic, std::uint8_t crc_extra) {
  std::uint16_t crc = crc16Mcrf4xx(std::span(frame + 1, after_magic));
  crc = crc16Mcrf4xx(std::span(&crc_extra, 1), crc);
  const std::uint8_t* sent = frame + 1 + after_magic;
  return (crc & 0xFF) == sent[0] && (crc >> 8) == sent[1];
}

}  // namespace

void Parser::push(std::uint8_t byte) {
  // next() returns nullptr only while a candidate is shorter than it needs, so there is room.
  buffer_[size_++] = byte;
  ++stats_.bytes;
}

void Parser::drop(std::size_t count) {
  std::memmove(buffer_, buffer_ + count, size_ - count);
  size_ -= count;
}

void Parser::followSequence(std::uint8_t system_id, std::uint8_t component_id, std::uint8_t sequence) {
  for (std::size_t i = 0; i < sender_count_; ++i) {
    Sender& sender = senders_[i];
    if (sender.system_id != system_id || sender.component_id != component_id) continue;
    const std::uint8_t expected = static_cast<std::uint8_t>(sender.last_sequence + 1);
    if (sequence != expected) {
      ++stats_.sequence_gaps;
      stats_.sequence_missed += static_cast<std::uint8_t>(sequence - expected);
    }
    sender.last_sequence = sequence;
    return;
  }
  if (sender_count_ < kMaxSenders) {
    senders_[sender_count_++] = {system_id, component_id, sequence};
  } else {
    ++stats_.untracked_sender_frames;
  }
}

const Frame* Parser::next() {
  while (size_ > 0) {
    const std::uint8_t* b = buffer_;
    if (b[0] == kMagicV1) {
      // 0xFE len seq sysid compid msgid payload crc: recognised only when it checks.
      if (size_ < 6) return nullptr;
      const MessageInfo* info = findCommonMessage(b[5]);
      const std::size_t total = 8 + std::size_t{b[1]};
      if (info != nullptr && b[1] <= info->full_length) {
        if (size_ < total) return nullptr;
        if (checksumHolds(b, 5 + std::size_t{b[1]}, info->crc_extra)) {
          ++stats_.mavlink1_frames;
          stats_.skipped_bytes += total;
          followSequence(b[3], b[4], b[2]);
          drop(total);
          continue;
        }
      }
      ++stats_.garbage_bytes;
      drop(1);
      continue;
    }
    if (b[0] != kMagicV2) {
      ++stats_.garbage_bytes;
      drop(1);
      continue;
    }
    if (size_ < kHeaderBytes) return nullptr;
    const std::uint8_t length = b[1];
    const std::uint8_t incompat = b[2];
    const std::uint32_t id = b[7] | (std::uint32_t{b[8]} << 8) | (std::uint32_t{b[9]} << 16);
    const MessageInfo* info = findCommonMessage(id);
    std::uint64_t* refused = nullptr;
    if ((incompat & ~kIncompatSigned) != 0) {
      refused = &stats_.unsupported_incompat_flags;
    } else if (info == nullptr) {
      refused = &stats_.unknown_message_id;
    } else if (length > info->full_length) {
      refused = &stats_.bad_length;
    } else {
      const std::size_t unsigned_total = kHeaderBytes + length + kChecksumBytes;
      if (size_ < unsigned_total) return nullptr;
      if (!checksumHolds(b, kHeaderBytes - 1 + length, info->crc_extra)) {
        refused = &stats_.bad_checksum;
      } else if ((incompat & kIncompatSigned) != 0) {
        const std::size_t total = unsigned_total + kSignatureBytes;
        if (size_ < total) return nullptr;
        ++stats_.unsupported_incompat_flags;
        stats_.skipped_bytes += total;
        followSequence(b[5], b[6], b[4]);
        drop(total);
        continue;
      } else if (findMessage(id) == nullptr) {
        // A common message coni does not decode (SYS_STATUS, ALTITUDE, ...): checked, skipped whole.
        ++stats_.other_frames;
        stats_.other_bytes += unsigned_total;
        followSequence(b[5], b[6], b[4]);
        drop(unsigned_total);
        continue;
      } else {
        frame_.header = {b[4], b[5], b[6], b[3], id, length};
        std::memcpy(frame_.payload, b + kHeaderBytes, length);
        std::memset(frame_.payload + length, 0, kMaxPayloadBytes - length);
        ++stats_.frames;
        stats_.frame_bytes += unsigned_total;
        followSequence(b[5], b[6], b[4]);
        drop(unsigned_total);
        return &frame_;
      }
    }
    ++*refused;
    ++stats_.garbage_bytes;
    drop(1);
  }
  return nullptr;
}

}  // namespace coni::mavlink
