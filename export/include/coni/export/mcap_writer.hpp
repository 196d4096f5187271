#pragma once
// An MCAP writer (the MCAP format, major version 0; docs/foxglove.md): the file streamed to an
// ostream as it is written (a chunk at a time in memory), messages in uncompressed chunks with their message indexes, a summary section (schemas,
// channels, statistics, metadata and chunk indexes, grouped, with summary offsets) and the
// footer, so that an indexed reader (Foxglove Studio, @mcap/core's McapIndexedReader) seeks in
// it. Integers little-endian; every CRC the format carries is filled in.
#include <cstdint>
#include <map>
#include <ostream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace coni::exporter {

// CRC-32 (ISO-HDLC, zlib's: reflected polynomial 0xEDB88320, initial and final XOR 0xFFFFFFFF)
// of `bytes`, continuing from a CRC of earlier bytes (0 starts one).
std::uint32_t crc32(std::string_view bytes, std::uint32_t crc = 0);

// The record opcodes this writer uses (the specification's numbers).
enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

inline constexpr char kMcapMagic[] = "\x89MCAP0\r\n";  // 8 bytes: the file's first and last
using McapMap = std::vector<std::pair<std::string, std::string>>;  // Map<string, string>, in this order

// One record: opcode, uint64 content length, content.
std::string mcapRecord(Opcode opcode, std::string_view content);
// The specification's serialisations, appended to `out`.
void putU16(std::string& out, std::uint16_t value);
void putU32(std::string& out, std::uint32_t value);
void putU64(std::string& out, std::uint64_t value);
void putString(std::string& out, std::string_view text);  // uint32 byte length, then the bytes
void putMap(std::string& out, const McapMap& map);        // uint32 byte length, then key, value, ...

class McapWriter {
 public:
  // Writes the magic and the Header record to `out` (`profile` empty: none of the well-known
  // profiles). `out` must outlive the writer; its failures are the caller's to check.
  McapWriter(std::ostream& out, std::string_view library, std::string_view profile = "",
             std::size_t chunk_bytes = kDefaultChunkBytes);
  static constexpr std::size_t kDefaultChunkBytes = std::size_t{1} << 20;

  // Ids count from 1. Throws std::logic_error after finish() or past 65535 of either.
  std::uint16_t addSchema(std::string_view name, std::string_view encoding, std::string_view data);
  std::uint16_t addChannel(std::uint16_t schema_id, std::string_view topic, std::string_view message_encoding,
                           const McapMap& metadata = {});
  // A message on a channel added before; its sequence is the channel's message count. Log times
  // must not decrease over the file (std::logic_error): chunks then cover disjoint spans.
  void addMessage(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
                  std::string_view data);
  void addMetadata(std::string_view name, const McapMap& metadata);
  // Closes the last chunk, writes Data End, the summary, the footer and the magic.
  void finish();

  std::uint64_t messageCount(std::uint16_t channel_id) const;
  std::uint64_t bytesWritten() const { return offset_; }

 private:
  struct ChunkIndex {
    std::uint64_t start_ns, end_ns, offset, length, index_length, records_size;
    std::vector<std::pair<std::uint16_t, std::uint64_t>> index_offsets;
  };
  void closeChunk();
  void requireOpen() const;
  void write(std::string_view bytes);  // to the file, counted, and into the data section's CRC until Data End

  std::ostream& out_;
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;
  std::string chunk_, schema_records_, channel_records_;
  std::size_t chunk_bytes_;
  std::uint16_t schemas_ = 0, channels_ = 0;
  std::vector<std::uint64_t> message_counts_;  // per channel id - 1
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_messages_;  // channel: (log time, offset in chunk)
  std::uint64_t chunk_start_ns_ = 0, chunk_end_ns_ = 0, first_ns_ = 0, last_ns_ = 0, messages_ = 0;
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> metadata_offsets_;  // (offset, length)
  std::vector<std::string> metadata_names_;
  bool finished_ = false;
};

}  // namespace coni::exporter
