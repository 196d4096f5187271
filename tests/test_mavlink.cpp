// The MAVLink 2 codec and stream parser (mavlink/, docs/mavlink.md). What is checked here is
// coni's codec against itself and the published facts (the CRC's check value, hand-made
// frames); the cross-check against node-mavlink is the ctest mavlink_crosscheck.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string_view>
#include <tuple>
#include <vector>

#include "coni/mavlink/codec.hpp"
#include "coni/mavlink/parser.hpp"

namespace coni::mavlink {
namespace {

using Bytes = std::vector<std::uint8_t>;
using AllMessages = std::tuple<Heartbeat, SetAttitudeTarget, AttitudeQuaternion, HighresImu, Odometry, Timesync,
                               CommandLong, CommandAck, Statustext>;

template <class F>
void forEachMessage(F&& f) {
  std::apply([&](auto... message) { (f(message), ...); }, AllMessages{});
}

template <class Message>
Bytes encoded(const Message& message, FrameHeader header = {}) {
  Bytes out(kMaxFrameBytes);
  out.resize(encode(message, header, out));
  return out;
}

struct Parsed {
  std::vector<Frame> frames;
  Parser parser;
};

// Feeds stream in chunks of 1..max_chunk bytes.
void feed(Parsed& parsed, const Bytes& stream, std::mt19937_64& random, std::size_t max_chunk) {
  std::size_t at = 0;
  while (at < stream.size()) {
    const std::size_t chunk = std::min<std::size_t>(stream.size() - at, 1 + random() % max_chunk);
    parsed.parser.feed(std::span(stream.data() + at, chunk), [&](const Frame& frame) { parsed.frames.push_back(frame); });
    at += chunk;
  }
}

Parsed parse(const Bytes& stream) {
  Parsed parsed;
  parsed.parser.feed(stream, [&](const Frame& frame) { parsed.frames.push_back(frame); });
  return parsed;
}

void expectCountsAddUp(const Parser& parser) {
  const ParserStats& s = parser.stats();
  EXPECT_EQ(s.bytes, s.frame_bytes + s.other_bytes + s.skipped_bytes + s.garbage_bytes + parser.pending());
}

void append(Bytes& to, const Bytes& from) { to.insert(to.end(), from.begin(), from.end()); }

// A frame's checksum recomputed after its bytes were changed by hand.
void reseal(Bytes& frame, std::uint8_t crc_extra) {
  const std::size_t crc_at = kHeaderBytes + frame[1];
  std::uint16_t crc = crc16Mcrf4xx(std::span(frame.data() + 1, crc_at - 1));
  crc = crc16Mcrf4xx(std::span(&crc_extra, 1), crc);
  frame[crc_at] = static_cast<std::uint8_t>(crc);
  frame[crc_at + 1] = static_cast<std::uint8_t>(crc >> 8);
}

TEST(MavlinkCrc, MatchesThePublishedCheckValueOfCrc16Mcrf4xx) {
  const std::string_view check = "123456789";
  EXPECT_EQ(crc16Mcrf4xx(std::span(reinterpret_cast<const std::uint8_t*>(check.data()), check.size())), 0x6F91);
}

TEST(MavlinkCodec, KnowsTheNineMessagesByIdWithTheirPublishedCrcExtra) {
  // common.xml's CRC_EXTRA (also static_asserted in codec.cpp, from the field lists).
  const std::pair<std::uint32_t, int> published[] = {{0, 50},   {82, 49},  {31, 246}, {105, 93}, {331, 91},
                                                     {111, 34}, {76, 152}, {77, 143}, {253, 83}};
  EXPECT_EQ(knownMessages().size(), std::size(published));
  for (const auto& [id, crc_extra] : published) {
    ASSERT_NE(findMessage(id), nullptr) << id;
    EXPECT_EQ(findMessage(id)->crc_extra, crc_extra) << id;
  }
  EXPECT_EQ(findMessage(1), nullptr);  // SYS_STATUS: not one of ours
}

TEST(MavlinkCodec, TheCommonTableHoldsEveryCommonMessageSortedWithTheNineAsComputed) {
  const std::span<const MessageInfo> common = commonMessages();
  // mavlink-mappings 1.0.21-20250824-1: 214 messages of common.xml, HEARTBEAT (minimal.xml) and
  // AUTOPILOT_VERSION (standard.xml). mavlink_crosscheck compares every entry with the package.
  EXPECT_EQ(common.size(), 216u);
  for (std::size_t i = 0; i < common.size(); ++i) {
    if (i > 0) {
      EXPECT_LT(common[i - 1].id, common[i].id);
    }
    EXPECT_LE(common[i].base_length, common[i].full_length) << common[i].name;
    EXPECT_EQ(findCommonMessage(common[i].id), &common[i]);
  }
  for (const MessageInfo& info : knownMessages()) {
    const MessageInfo* entry = findCommonMessage(info.id);
    ASSERT_NE(entry, nullptr) << info.name;
    EXPECT_EQ(std::string_view(entry->name), info.name);
    EXPECT_EQ(entry->crc_extra, info.crc_extra);
    EXPECT_EQ(entry->base_length, info.base_length);
    EXPECT_EQ(entry->full_length, info.full_length);
  }
  // Published values of the generated C headers (MAVLINK_MSG_ID_SYS_STATUS_CRC, _MIN_LEN, _LEN).
  ASSERT_NE(findCommonMessage(1), nullptr);
  EXPECT_EQ(std::string_view(findCommonMessage(1)->name), "SYS_STATUS");
  EXPECT_EQ(findCommonMessage(1)->crc_extra, 124);
  EXPECT_EQ(findCommonMessage(1)->base_length, 31);
  EXPECT_EQ(findCommonMessage(1)->full_length, 43);
  EXPECT_EQ(findCommonMessage(3), nullptr);      // no message 3 in the common set
  EXPECT_EQ(findCommonMessage(11000), nullptr);  // ardupilotmega.xml's, not common's
}

TEST(MavlinkCodec, AHeartbeatIsTheFrameWrittenByHandFromTheSpecification) {
  Heartbeat heartbeat;
  heartbeat.type = 2;                 // quadrotor
  heartbeat.autopilot = 12;           // PX4
  heartbeat.base_mode = 0x81;
  heartbeat.custom_mode = 0x04030201;
  heartbeat.system_status = 4;
  const Bytes frame = encoded(heartbeat, {.sequence = 7, .system_id = 1, .component_id = 191});
  // Wire order: custom_mode (uint32, little-endian) first, then the uint8 fields as declared.
  Bytes expected = {0xFD, 9, 0, 0, 7, 1, 191, 0, 0, 0, 0x01, 0x02, 0x03, 0x04, 2, 12, 0x81, 4, 3, 0, 0};
  reseal(expected, 50);
  EXPECT_EQ(frame, expected);
  // A 24-bit id lands little-endian: ODOMETRY is 331 = 0x00014B.
  const Bytes odometry = encoded(Odometry{.time_usec = 1});
  EXPECT_EQ(odometry[7], 0x4B);
  EXPECT_EQ(odometry[8], 0x01);
  EXPECT_EQ(odometry[9], 0x00);
}

TEST(MavlinkCodec, EveryMessageRoundTripsRandomFieldValues) {
  std::mt19937_64 random(21);
  forEachMessage([&](auto message) {
    using Message = decltype(message);
    const MessageInfo& info = *findMessage(Message::kId);
    for (int trial = 0; trial < 500; ++trial) {
      // Random field values: a random payload read as the message, its tail zero in a third of
      // the trials so that truncation is exercised too.
      Frame frame;
      frame.header = {.sequence = static_cast<std::uint8_t>(random()), .system_id = static_cast<std::uint8_t>(random()),
                      .component_id = static_cast<std::uint8_t>(random()), .compat_flags = 0,
                      .message_id = Message::kId, .payload_length = info.full_length};
      for (std::size_t i = 0; i < info.full_length; ++i) frame.payload[i] = static_cast<std::uint8_t>(random());
      if (trial % 3 == 0) {
        const std::size_t zeros = random() % (info.full_length + 1);
        std::memset(frame.payload + info.full_length - zeros, 0, zeros);
      }
      Message decoded;
      ASSERT_TRUE(decode(frame, decoded));
      const Bytes bytes = encoded(decoded, frame.header);
      Parsed parsed = parse(bytes);
      ASSERT_EQ(parsed.frames.size(), 1u) << Message::kName;
      const Frame& back = parsed.frames[0];
      EXPECT_EQ(back.header.sequence, frame.header.sequence);
      EXPECT_EQ(back.header.system_id, frame.header.system_id);
      EXPECT_EQ(back.header.component_id, frame.header.component_id);
      EXPECT_EQ(back.header.message_id, Message::kId);
      EXPECT_EQ(std::memcmp(back.payload, frame.payload, kMaxPayloadBytes), 0) << Message::kName << " trial " << trial;
      // Decoding the frame again gives the same message: its encoding is the same bytes.
      Message again;
      ASSERT_TRUE(decode(back, again));
      EXPECT_EQ(encoded(again, frame.header), bytes);
      // A frame of another message is refused and leaves the message alone.
      Heartbeat untouched;
      untouched.custom_mode = 77;
      if (Message::kId != Heartbeat::kId) {
        EXPECT_FALSE(decode(back, untouched));
        EXPECT_EQ(untouched.custom_mode, 77u);
      }
    }
  });
}

TEST(MavlinkCodec, TrailingZerosAreCutOnSendAndReadBackAsZeros) {
  SetAttitudeTarget command;
  command.time_boot_ms = 1234;
  command.q = {1.0f, 0.0f, 0.0f, 0.0f};
  command.body_yaw_rate_radps = 0.5f;
  command.thrust_normalised = 0.6f;
  command.target_system = 1;
  // type_mask and the extension thrust_body are zero: the payload ends at target_system.
  const Bytes frame = encoded(command);
  EXPECT_EQ(frame[1], 37);
  EXPECT_EQ(frame.size(), kHeaderBytes + 37 + kChecksumBytes);
  Parsed parsed = parse(frame);
  ASSERT_EQ(parsed.frames.size(), 1u);
  SetAttitudeTarget back;
  back.type_mask = 9;  // must be overwritten by the zero-extension
  back.thrust_body_normalised = {1.0f, 2.0f, 3.0f};
  ASSERT_TRUE(decode(parsed.frames[0], back));
  EXPECT_EQ(back.time_boot_ms, 1234u);
  EXPECT_EQ(back.q, command.q);
  EXPECT_EQ(back.body_yaw_rate_radps, 0.5f);
  EXPECT_EQ(back.thrust_normalised, 0.6f);
  EXPECT_EQ(back.target_system, 1);
  EXPECT_EQ(back.type_mask, 0);
  EXPECT_EQ(back.thrust_body_normalised, (std::array<float, 3>{}));

  // An all-zero message keeps its first byte (MAVLink 2); an empty payload, which some senders
  // write, reads as all zeros too.
  const Bytes zero = encoded(Timesync{});
  EXPECT_EQ(zero[1], 1);
  Bytes empty = {0xFD, 0, 0, 0, 0, 1, 1, 111, 0, 0, 0, 0};
  reseal(empty, findMessage(Timesync::kId)->crc_extra);
  Parsed from_empty = parse(empty);
  ASSERT_EQ(from_empty.frames.size(), 1u);
  Timesync sync{.tc1_ns = 5, .ts1_ns = 6};
  ASSERT_TRUE(decode(from_empty.frames[0], sync));
  EXPECT_EQ(sync.tc1_ns, 0);
  EXPECT_EQ(sync.ts1_ns, 0);

  // A buffer shorter than the untruncated frame is refused, even when the truncated one fits.
  std::uint8_t small[kHeaderBytes + 50 + kChecksumBytes];
  EXPECT_EQ(encode(command, {}, small), 0u);
}

// A stream of n random frames of every kind, and their bytes one after another.
struct Traffic {
  Bytes stream;
  std::vector<Bytes> frames;
};

Traffic randomTraffic(std::mt19937_64& random, int n) {
  Traffic traffic;
  std::uint8_t sequence = 0;
  for (int i = 0; i < n; ++i) {
    const MessageInfo& info = knownMessages()[random() % knownMessages().size()];
    Frame frame;
    frame.header = {.sequence = sequence++, .system_id = 1, .component_id = 1, .compat_flags = 0,
                    .message_id = info.id, .payload_length = info.full_length};
    for (std::size_t j = 0; j < info.full_length; ++j) frame.payload[j] = static_cast<std::uint8_t>(random());
    forEachMessage([&](auto message) {
      if (!decode(frame, message)) return;
      traffic.frames.push_back(encoded(message, frame.header));
    });
    append(traffic.stream, traffic.frames.back());
  }
  return traffic;
}

Bytes frameBytes(const Frame& frame) {
  Bytes out;
  forEachMessage([&](auto message) {
    if (decode(frame, message)) out = encoded(message, frame.header);
  });
  return out;
}

TEST(MavlinkParser, FindsEveryFrameBetweenGarbageAndSplitAcrossReads) {
  std::mt19937_64 random(2101);
  const Traffic traffic = randomTraffic(random, 300);
  Bytes stream;
  std::size_t garbage = 0;
  for (const Bytes& frame : traffic.frames) {
    const std::size_t n = random() % 40;
    for (std::size_t i = 0; i < n; ++i) stream.push_back(static_cast<std::uint8_t>(random()));
    // Magic bytes among the garbage start candidates that must fail without eating frames.
    if (n > 0 && random() % 2 == 0) stream[stream.size() - 1 - random() % n] = kMagicV2;
    garbage += n;
    append(stream, frame);
  }
  for (const std::size_t max_chunk : {std::size_t{1}, std::size_t{7}, std::size_t{4096}}) {
    Parsed parsed;
    feed(parsed, stream, random, max_chunk);
    ASSERT_EQ(parsed.frames.size(), traffic.frames.size()) << "chunks up to " << max_chunk;
    for (std::size_t i = 0; i < parsed.frames.size(); ++i) EXPECT_EQ(frameBytes(parsed.frames[i]), traffic.frames[i]);
    EXPECT_EQ(parsed.parser.stats().garbage_bytes, garbage);
    EXPECT_EQ(parsed.parser.pending(), 0u);
    EXPECT_EQ(parsed.parser.stats().sequence_gaps, 0u);
    expectCountsAddUp(parsed.parser);
  }
}

TEST(MavlinkParser, AFrameHiddenInsideOneWithABadChecksumIsFound) {
  const Bytes inner = encoded(Heartbeat{.custom_mode = 42}, {.sequence = 3, .system_id = 1, .component_id = 1});
  Statustext text{.severity = 6};
  std::memcpy(text.text.data(), inner.data(), inner.size());  // the heartbeat's bytes in the text
  text.text[inner.size()] = 'x';
  Bytes outer = encoded(text, {.sequence = 2, .system_id = 1, .component_id = 1});
  outer.back() ^= 0x5A;  // a corrupted checksum
  Parsed parsed = parse(outer);
  ASSERT_EQ(parsed.frames.size(), 1u);
  Heartbeat heartbeat;
  ASSERT_TRUE(decode(parsed.frames[0], heartbeat));
  EXPECT_EQ(heartbeat.custom_mode, 42u);
  EXPECT_EQ(parsed.parser.stats().bad_checksum, 1u);
  EXPECT_EQ(parsed.parser.stats().garbage_bytes, outer.size() - inner.size());
  expectCountsAddUp(parsed.parser);
}

TEST(MavlinkParser, ATruncatedFrameWaitsThenGivesWayToTheNextWholeOne) {
  const Bytes frame = encoded(Odometry{.time_usec = 99, .x_m = 1.5f});
  const Bytes cut(frame.begin(), frame.end() - 3);
  Parsed parsed = parse(cut);
  EXPECT_TRUE(parsed.frames.empty());
  EXPECT_EQ(parsed.parser.pending(), cut.size());
  expectCountsAddUp(parsed.parser);
  // The cut frame's candidate takes the next frame's first bytes as its own, fails its
  // checksum, and the search from the byte after its magic finds the whole frame.
  parsed.parser.feed(frame, [&](const Frame& f) { parsed.frames.push_back(f); });
  ASSERT_EQ(parsed.frames.size(), 1u);
  EXPECT_EQ(frameBytes(parsed.frames[0]), frame);
  EXPECT_EQ(parsed.parser.stats().bad_checksum, 1u);
  EXPECT_EQ(parsed.parser.stats().garbage_bytes, cut.size());
  EXPECT_EQ(parsed.parser.pending(), 0u);
  expectCountsAddUp(parsed.parser);
}

TEST(MavlinkParser, RefusesAndCountsEachKindOfFrameItCannotHandOut) {
  const std::uint8_t heartbeat_crc = findMessage(Heartbeat::kId)->crc_extra;
  const Bytes good = encoded(Heartbeat{.custom_mode = 1}, {.sequence = 0, .system_id = 1, .component_id = 1});
  Bytes stream;
  // Signed: the checksum holds, the 13-byte signature follows; skipped whole.
  Bytes signed_frame = good;
  signed_frame[2] = kIncompatSigned;
  reseal(signed_frame, heartbeat_crc);
  signed_frame.insert(signed_frame.end(), kSignatureBytes, 0xAB);
  append(stream, signed_frame);
  // An incompatibility flag MAVLink does not define.
  Bytes flagged = good;
  flagged[2] = 0x02;
  reseal(flagged, heartbeat_crc);
  append(stream, flagged);
  // An id outside the common set (11000 = 0x002AF8, ardupilotmega.xml's): its checksum cannot be checked.
  Bytes unknown = good;
  unknown[7] = 0xF8;
  unknown[8] = 0x2A;
  ASSERT_EQ(findCommonMessage(11000), nullptr);
  append(stream, unknown);
  // A HEARTBEAT one byte longer than the message.
  Bytes longer = good;
  longer.insert(longer.begin() + kHeaderBytes + 9, 0x11);
  longer[1] = 10;
  reseal(longer, heartbeat_crc);
  append(stream, longer);
  // A MAVLink 1 HEARTBEAT: 0xFE len seq sysid compid msgid payload crc.
  Bytes v1 = {kMagicV1, 9, 1, 1, 1, 0};
  v1.insert(v1.end(), good.begin() + kHeaderBytes, good.begin() + kHeaderBytes + 9);
  std::uint16_t crc = crc16Mcrf4xx(std::span(v1.data() + 1, v1.size() - 1));
  crc = crc16Mcrf4xx(std::span(&heartbeat_crc, 1), crc);
  v1.push_back(static_cast<std::uint8_t>(crc));
  v1.push_back(static_cast<std::uint8_t>(crc >> 8));
  append(stream, v1);
  append(stream, good);

  Parsed parsed = parse(stream);
  const ParserStats& s = parsed.parser.stats();
  ASSERT_EQ(parsed.frames.size(), 1u);
  EXPECT_EQ(frameBytes(parsed.frames[0]), good);
  EXPECT_EQ(s.unsupported_incompat_flags, 2u);  // the signed frame and the unknown flag
  EXPECT_EQ(s.unknown_message_id, 1u);
  EXPECT_EQ(s.bad_length, 1u);
  EXPECT_EQ(s.bad_checksum, 0u);
  EXPECT_EQ(s.mavlink1_frames, 1u);
  EXPECT_EQ(s.skipped_bytes, signed_frame.size() + v1.size());
  EXPECT_EQ(s.garbage_bytes, flagged.size() + unknown.size() + longer.size());
  expectCountsAddUp(parsed.parser);
}

// A frame of a common message by hand: header, payload as given, checksum with its CRC_EXTRA.
Bytes commonFrame(std::uint32_t id, const Bytes& payload, std::uint8_t sequence) {
  Bytes frame = {kMagicV2, static_cast<std::uint8_t>(payload.size()), 0, 0, sequence, 1, 1,
                 static_cast<std::uint8_t>(id), static_cast<std::uint8_t>(id >> 8), static_cast<std::uint8_t>(id >> 16)};
  append(frame, payload);
  frame.resize(frame.size() + kChecksumBytes);
  reseal(frame, findCommonMessage(id)->crc_extra);
  return frame;
}

TEST(MavlinkParser, ChecksAndSkipsWholeTheCommonMessagesItDoesNotDecode) {
  std::mt19937_64 random(2102);
  Bytes stream;
  std::size_t other_bytes = 0;
  std::size_t others = 0;
  std::uint8_t sequence = 0;
  // Every common message coni does not decode, at full length and truncated, between HEARTBEATs.
  for (const MessageInfo& info : commonMessages()) {
    if (findMessage(info.id) != nullptr) continue;
    for (const std::size_t length : {std::size_t{info.full_length}, std::size_t{1} + random() % info.full_length}) {
      Bytes payload(length);
      for (std::uint8_t& byte : payload) byte = static_cast<std::uint8_t>(random());
      payload[0] = kMagicV2;  // a magic inside a skipped frame must start no candidate
      const Bytes other = commonFrame(info.id, payload, sequence++);
      append(stream, other);
      other_bytes += other.size();
      ++others;
      append(stream, encoded(Heartbeat{.custom_mode = sequence}, {.sequence = sequence++, .system_id = 1, .component_id = 1}));
    }
  }
  // A corrupted SYS_STATUS is refused like any bad checksum.
  Bytes corrupted = commonFrame(1, Bytes(31, 7), sequence);
  corrupted.back() ^= 1;
  append(stream, corrupted);

  Parsed parsed;
  feed(parsed, stream, random, 64);
  const ParserStats& s = parsed.parser.stats();
  EXPECT_EQ(parsed.frames.size(), others);  // the HEARTBEATs alone
  for (const Frame& frame : parsed.frames) EXPECT_EQ(frame.header.message_id, Heartbeat::kId);
  EXPECT_EQ(s.other_frames, others);
  EXPECT_EQ(s.other_bytes, other_bytes);
  EXPECT_EQ(s.bad_checksum, 1u);
  EXPECT_EQ(s.garbage_bytes, corrupted.size());
  EXPECT_EQ(s.sequence_gaps, 0u);  // skipped frames are followed too
  EXPECT_EQ(s.unknown_message_id, 0u);
  expectCountsAddUp(parsed.parser);
}

TEST(MavlinkParser, CountsSequenceGapsPerSystemAndComponent) {
  Bytes stream;
  for (const int sequence : {0, 1, 2, 5, 6, 255}) append(stream, encoded(Heartbeat{}, {.sequence = static_cast<std::uint8_t>(sequence), .system_id = 1, .component_id = 1}));
  for (const int sequence : {0, 1, 2}) append(stream, encoded(Heartbeat{}, {.sequence = static_cast<std::uint8_t>(sequence), .system_id = 1, .component_id = 2}));
  append(stream, encoded(Heartbeat{}, {.sequence = 0, .system_id = 1, .component_id = 1}));  // 255 -> 0 wraps
  Parsed parsed = parse(stream);
  EXPECT_EQ(parsed.frames.size(), 10u);
  EXPECT_EQ(parsed.parser.stats().sequence_gaps, 2u);      // 2 -> 5 and 6 -> 255
  EXPECT_EQ(parsed.parser.stats().sequence_missed, 250u);  // 3, 4 and 7..254
}

TEST(MavlinkParser, AFloodOfRandomBytesInventsNoFrame) {
  std::mt19937_64 random(211);
  Bytes flood(1 << 20);
  for (std::uint8_t& byte : flood) byte = static_cast<std::uint8_t>(random());
  Parsed parsed;
  feed(parsed, flood, random, 512);
  const ParserStats& s = parsed.parser.stats();
  EXPECT_TRUE(parsed.frames.empty());
  EXPECT_EQ(s.bytes, flood.size());
  EXPECT_EQ(s.skipped_bytes, 0u);
  EXPECT_EQ(s.mavlink1_frames, 0u);
  EXPECT_EQ(s.other_frames, 0u);
  // About one byte in 256 is a magic 0xFD, and each is refused for one reason.
  const std::uint64_t refused = s.bad_checksum + s.unknown_message_id + s.bad_length + s.unsupported_incompat_flags;
  EXPECT_NEAR(static_cast<double>(refused), flood.size() / 256.0, flood.size() / 256.0 * 0.1);
  expectCountsAddUp(parsed.parser);
  // The parser is still in step: a frame right after the flood comes out, even if a candidate
  // the flood left open takes its bytes first.
  const Bytes frame = encoded(CommandAck{.command = 400, .result = 0});
  parsed.parser.feed(frame, [&](const Frame& f) { parsed.frames.push_back(f); });
  ASSERT_EQ(parsed.frames.size(), 1u);
  EXPECT_EQ(frameBytes(parsed.frames[0]), frame);
  expectCountsAddUp(parsed.parser);
}

}  // namespace
}  // namespace coni::mavlink
