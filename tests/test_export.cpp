// The MCAP writer against bytes computed by hand from the specification (the record framing,
// the serialisations, the CRCs); the whole file is read back by @mcap/core in the mcap_export test.
#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "coni/export/mcap_writer.hpp"

namespace coni::exporter {
namespace {

std::string bytes(std::initializer_list<int> values) {
  std::string out;
  for (const int v : values) out += static_cast<char>(v);
  return out;
}

std::uint64_t u64At(const std::string& s, std::size_t at) {
  std::uint64_t v = 0;
  for (int k = 7; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(s[at + k]);
  return v;
}
std::uint32_t u32At(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int k = 3; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(s[at + k]);
  return v;
}

const std::string kMagic(kMcapMagic, 8);

TEST(McapWriter, Crc32IsTheIsoHdlcCrcWithItsCheckValue) {
  // The catalogue's check value of CRC-32/ISO-HDLC (zlib's crc32) is that of "123456789".
  EXPECT_EQ(crc32("123456789"), 0xCBF43926u);
  EXPECT_EQ(crc32(""), 0u);
  // Continued over a split, the CRC is the whole's: how the footer's CRC spans two buffers.
  EXPECT_EQ(crc32("6789", crc32("12345")), 0xCBF43926u);
}

TEST(McapWriter, SerialisesLittleEndianWithLengthPrefixes) {
  std::string out;
  putU16(out, 0x0102);
  putU32(out, 0x03040506);
  putU64(out, 0x0708090A0B0C0D0Eull);
  EXPECT_EQ(out, bytes({0x02, 0x01, 0x06, 0x05, 0x04, 0x03, 0x0E, 0x0D, 0x0C, 0x0B, 0x0A, 0x09, 0x08, 0x07}));
  out.clear();
  putString(out, "ab");
  EXPECT_EQ(out, bytes({2, 0, 0, 0, 'a', 'b'}));
  out.clear();
  putMap(out, {{"k", "v"}, {"key", ""}});  // the map's length counts its entries' bytes: 4+1+4+1 + 4+3+4+0 = 21
  EXPECT_EQ(out, bytes({21, 0, 0, 0, 1, 0, 0, 0, 'k', 1, 0, 0, 0, 'v', 3, 0, 0, 0, 'k', 'e', 'y', 0, 0, 0, 0}));
}

TEST(McapWriter, RecordIsOpcodeLengthContent) {
  EXPECT_EQ(mcapRecord(Opcode::kDataEnd, bytes({1, 2, 3, 4})), bytes({0x0F, 4, 0, 0, 0, 0, 0, 0, 0, 1, 2, 3, 4}));
}

TEST(McapWriter, StartsWithMagicAndHeaderAndEndsWithFooterAndMagic) {
  std::ostringstream out;
  McapWriter writer(out, "x");
  writer.finish();
  const std::string file = out.str();
  EXPECT_EQ(writer.bytesWritten(), file.size());
  ASSERT_GT(file.size(), 16u);
  // The magic, then the Header: opcode 1, length 9, profile "" and library "x".
  EXPECT_EQ(file.substr(0, 8), kMagic);
  EXPECT_EQ(file.substr(8, 18), bytes({0x01, 9, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 'x'}));
  // Data End right after: its CRC is that of every byte before it.
  EXPECT_EQ(file.substr(26, 9), bytes({0x0F, 4, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(u32At(file, 35), crc32(file.substr(0, 26)));
  // The footer (opcode 2, length 20) and the magic close the file.
  const std::size_t footer = file.size() - 8 - 29;
  EXPECT_EQ(file.substr(file.size() - 8), kMagic);
  EXPECT_EQ(file.substr(footer, 9), bytes({0x02, 20, 0, 0, 0, 0, 0, 0, 0}));
  const std::uint64_t summary_start = u64At(file, footer + 9);
  EXPECT_EQ(summary_start, 39u);  // after Data End
  // The summary's CRC: from its start through the footer's summary_offset_start field.
  EXPECT_EQ(u32At(file, footer + 25), crc32(file.substr(summary_start, footer + 25 - summary_start)));
  // No message: the summary holds the statistics only, opcode 0x0B, all counts zero.
  EXPECT_EQ(static_cast<unsigned char>(file[summary_start]), 0x0Bu);
}

TEST(McapWriter, MessageLivesInAChunkWithItsIndex) {
  std::ostringstream out;
  McapWriter writer(out, "x");
  const std::uint16_t schema = writer.addSchema("s", "jsonschema", "{}");
  const std::uint16_t channel = writer.addChannel(schema, "/t", "json");
  EXPECT_EQ(schema, 1);
  EXPECT_EQ(channel, 1);
  writer.addMessage(channel, 5, 5, "{}");
  EXPECT_EQ(writer.messageCount(channel), 1u);
  writer.finish();
  const std::string file = out.str();
  // The Message record by hand: opcode 5, length 2+4+8+8+2 = 24, channel 1, sequence 0, times 5, "{}".
  const std::string message = bytes({0x05, 24, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 5, 0, 0, 0, 0, 0, 0, 0,
                                     5, 0, 0, 0, 0, 0, 0, 0, '{', '}'});
  const std::size_t at = file.find(message);
  ASSERT_NE(at, std::string::npos);
  // Its chunk ends the record before it: opcode 6, then start and end 5, size 33, the CRC of the
  // records, compression "", the records' uint64 length.
  const std::size_t chunk = at - (1 + 8 + 8 + 8 + 8 + 4 + 4 + 8);
  EXPECT_EQ(static_cast<unsigned char>(file[chunk]), 0x06u);
  EXPECT_EQ(u64At(file, chunk + 9), 5u);
  EXPECT_EQ(u64At(file, chunk + 17), 5u);
  EXPECT_EQ(u64At(file, chunk + 25), message.size());
  EXPECT_EQ(u32At(file, chunk + 33), crc32(message));
  EXPECT_EQ(u32At(file, chunk + 37), 0u);
  EXPECT_EQ(u64At(file, chunk + 41), message.size());
  // The message index after it: channel 1, one (log time 5, offset 0) entry.
  EXPECT_EQ(file.substr(at + message.size(), 9 + 2 + 4 + 16),
            bytes({0x07, 22, 0, 0, 0, 0, 0, 0, 0, 1, 0, 16, 0, 0, 0, 5, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}));
}

TEST(McapWriter, RefusesDecreasingLogTimesAndUnknownChannels) {
  std::ostringstream out;
  McapWriter writer(out, "x");
  const std::uint16_t channel = writer.addChannel(0, "/t", "json");
  writer.addMessage(channel, 10, 10, "{}");
  EXPECT_THROW(writer.addMessage(channel, 9, 9, "{}"), std::logic_error);
  EXPECT_THROW(writer.addMessage(2, 10, 10, "{}"), std::logic_error);
  EXPECT_THROW(writer.addChannel(7, "/u", "json"), std::logic_error);
  writer.finish();
  EXPECT_THROW(writer.addMessage(channel, 11, 11, "{}"), std::logic_error);
}

}  // namespace
}  // namespace coni::exporter
