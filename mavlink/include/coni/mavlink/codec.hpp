#pragma once
// The MAVLink 2 codec (docs/mavlink.md): a message to a frame in the caller's buffer, a frame's
// payload back to a message. Neither allocates nor throws. A frame on the wire:
//
//   0xFD | len | incompat | compat | seq | sysid | compid | msgid (3, little-endian) | payload (len) | crc (2)
//
// The payload's fields are little-endian in MAVLink's wire order; trailing zero bytes are cut on
// send (the first byte stays) and zero-extended on read. The checksum is CRC-16/MCRF4XX (X.25)
// over the frame after the magic, then over the message's CRC_EXTRA. coni sends no signed frames.
#include <cstddef>
#include <cstdint>
#include <span>

#include "coni/mavlink/messages.hpp"

namespace coni::mavlink {

inline constexpr std::uint8_t kMagicV2 = 0xFD;
inline constexpr std::uint8_t kMagicV1 = 0xFE;
inline constexpr std::uint8_t kIncompatSigned = 0x01;  // the only incompatibility flag MAVLink 2 defines
inline constexpr std::size_t kHeaderBytes = 10;
inline constexpr std::size_t kChecksumBytes = 2;
inline constexpr std::size_t kSignatureBytes = 13;
inline constexpr std::size_t kMaxPayloadBytes = 255;
inline constexpr std::size_t kMaxFrameBytes = kHeaderBytes + kMaxPayloadBytes + kChecksumBytes;  // unsigned

struct FrameHeader {
  std::uint8_t sequence = 0;
  std::uint8_t system_id = 0;
  std::uint8_t component_id = 0;
  std::uint8_t compat_flags = 0;
  std::uint32_t message_id = 0;     // 24 bits
  std::uint8_t payload_length = 0;  // as sent, before zero-extension
};

// A checked frame without its magic, checksum and incompatibility flags (always 0: the parser
// hands out no others). Bytes of payload past payload_length read as zero.
struct Frame {
  FrameHeader header;
  std::uint8_t payload[kMaxPayloadBytes] = {};
};

// What the codec knows of a message: its CRC_EXTRA and its payload lengths without and with
// extensions (for the nine decoded messages computed from the field list at compile time and
// checked against common.xml's).
struct MessageInfo {
  std::uint32_t id;
  const char* name;
  std::uint8_t crc_extra;
  std::uint8_t base_length;
  std::uint8_t full_length;
};
std::span<const MessageInfo> knownMessages();              // the nine coni encodes and decodes
const MessageInfo* findMessage(std::uint32_t message_id);  // nullptr for an id coni does not speak

// Every message of MAVLink's common message set (common.xml with standard.xml and minimal.xml
// that it includes), sorted by id: what the parser needs to check and skip a frame it does not
// decode. Generated from mavlink-mappings (mavlink/tools/gen_common_table.mjs).
std::span<const MessageInfo> commonMessages();
const MessageInfo* findCommonMessage(std::uint32_t message_id);  // nullptr outside the common set

// CRC-16/MCRF4XX, continuing from crc (0xFFFF starts one).
std::uint16_t crc16Mcrf4xx(std::span<const std::uint8_t> bytes, std::uint16_t crc = 0xFFFF);

// Writes the frame of message into out with header's sequence, ids and compatibility flags (its
// message_id and payload_length are the message's); returns the frame's length, or 0 when out
// is shorter than the untruncated frame (kHeaderBytes + full_length + kChecksumBytes).
template <class Message>
std::size_t encode(const Message& message, const FrameHeader& header, std::span<std::uint8_t> out);

// Fills message from frame; false (message untouched) when the frame carries another message.
template <class Message>
bool decode(const Frame& frame, Message& message);

}  // namespace coni::mavlink
