#include "coni/export/mcap_writer.hpp"

#include <array>
#include <limits>
#include <stdexcept>

namespace coni::exporter {

namespace {

constexpr std::array<std::uint32_t, 256> kCrcTable = [] {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t n = 0; n < 256; ++n) {
    std::uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[n] = c;
  }
  return table;
}();

constexpr std::size_t kMagicBytes = sizeof(kMcapMagic) - 1;

std::uint32_t narrowLength(std::size_t size, const char* what) {
  if (size > std::numeric_limits<std::uint32_t>::max())
    throw std::length_error(std::string("MCAP: ") + what + " longer than a uint32 length prefix holds");
  return static_cast<std::uint32_t>(size);
}

}  // namespace

std::uint32_t crc32(std::string_view bytes, std::uint32_t crc) {
  crc = ~crc;
  for (const char byte : bytes) crc = kCrcTable[(crc ^ static_cast<unsigned char>(byte)) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

void putU16(std::string& out, std::uint16_t value) {
  for (int k = 0; k < 2; ++k) out += static_cast<char>((value >> (8 * k)) & 0xFF);
}
void putU32(std::string& out, std::uint32_t value) {
  for (int k = 0; k < 4; ++k) out += static_cast<char>((value >> (8 * k)) & 0xFF);
}
void putU64(std::string& out, std::uint64_t value) {
  for (int k = 0; k < 8; ++k) out += static_cast<char>((value >> (8 * k)) & 0xFF);
}
void putString(std::string& out, std::string_view text) {
  putU32(out, narrowLength(text.size(), "a string"));
  out.append(text);
}
void putMap(std::string& out, const McapMap& map) {
  std::string entries;
  for (const auto& [key, value] : map) putString(entries, key), putString(entries, value);
  putU32(out, narrowLength(entries.size(), "a map"));
  out += entries;
}

std::string mcapRecord(Opcode opcode, std::string_view content) {
  std::string record;
  record.reserve(9 + content.size());
  record += static_cast<char>(opcode);
  putU64(record, content.size());
  record.append(content);
  return record;
}

McapWriter::McapWriter(std::ostream& out, std::string_view library, std::string_view profile, std::size_t chunk_bytes)
    : out_(out), chunk_bytes_(chunk_bytes) {
  write(std::string_view(kMcapMagic, kMagicBytes));
  std::string header;
  putString(header, profile);
  putString(header, library);
  write(mcapRecord(Opcode::kHeader, header));
}

void McapWriter::write(std::string_view bytes) {
  out_.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  data_crc_ = crc32(bytes, data_crc_);
  offset_ += bytes.size();
}

void McapWriter::requireOpen() const {
  if (finished_) throw std::logic_error("McapWriter: used after finish()");
}

std::uint16_t McapWriter::addSchema(std::string_view name, std::string_view encoding, std::string_view data) {
  requireOpen();
  if (schemas_ == std::numeric_limits<std::uint16_t>::max()) throw std::logic_error("McapWriter: more than 65535 schemas");
  const std::uint16_t id = ++schemas_;
  std::string content;
  putU16(content, id);
  putString(content, name);
  putString(content, encoding);
  putU32(content, narrowLength(data.size(), "a schema's data"));
  content.append(data);
  const std::string record = mcapRecord(Opcode::kSchema, content);
  closeChunk();  // written in the data section, before any message that needs it
  write(record);
  schema_records_ += record;  // and again in the summary
  return id;
}

std::uint16_t McapWriter::addChannel(std::uint16_t schema_id, std::string_view topic, std::string_view message_encoding,
                                     const McapMap& metadata) {
  requireOpen();
  if (schema_id > schemas_) throw std::logic_error("McapWriter: channel on an unknown schema");
  if (channels_ == std::numeric_limits<std::uint16_t>::max()) throw std::logic_error("McapWriter: more than 65535 channels");
  const std::uint16_t id = ++channels_;
  std::string content;
  putU16(content, id);
  putU16(content, schema_id);
  putString(content, topic);
  putString(content, message_encoding);
  putMap(content, metadata);
  const std::string record = mcapRecord(Opcode::kChannel, content);
  closeChunk();
  write(record);
  channel_records_ += record;
  message_counts_.push_back(0);
  return id;
}

void McapWriter::addMessage(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
                            std::string_view data) {
  requireOpen();
  if (channel_id == 0 || channel_id > channels_) throw std::logic_error("McapWriter: message on an unknown channel");
  if (messages_ > 0 && log_time_ns < last_ns_) throw std::logic_error("McapWriter: log time decreases");
  std::uint64_t& count = message_counts_[channel_id - 1];
  if (count > std::numeric_limits<std::uint32_t>::max()) throw std::logic_error("McapWriter: sequence past uint32");
  std::string content;
  content.reserve(22 + data.size());
  putU16(content, channel_id);
  putU32(content, static_cast<std::uint32_t>(count));
  putU64(content, log_time_ns);
  putU64(content, publish_time_ns);
  content.append(data);
  if (chunk_.empty()) chunk_start_ns_ = log_time_ns;
  chunk_end_ns_ = log_time_ns;
  chunk_messages_[channel_id].emplace_back(log_time_ns, chunk_.size());
  chunk_ += mcapRecord(Opcode::kMessage, content);
  if (messages_ == 0) first_ns_ = log_time_ns;
  last_ns_ = log_time_ns;
  ++messages_;
  ++count;
  if (chunk_.size() >= chunk_bytes_) closeChunk();
}

void McapWriter::closeChunk() {
  if (chunk_.empty()) return;
  std::string content;
  putU64(content, chunk_start_ns_);
  putU64(content, chunk_end_ns_);
  putU64(content, chunk_.size());    // uncompressed size
  putU32(content, crc32(chunk_));    // of the uncompressed records
  putString(content, "");            // no compression
  putU64(content, chunk_.size());
  content += chunk_;
  ChunkIndex index{chunk_start_ns_, chunk_end_ns_, offset_, 0, 0, chunk_.size(), {}};
  write(mcapRecord(Opcode::kChunk, content));
  index.length = offset_ - index.offset;
  const std::uint64_t indexes_start = offset_;
  for (const auto& [channel, entries] : chunk_messages_) {  // by channel id, one record each
    std::string record;
    putU16(record, channel);
    putU32(record, narrowLength(entries.size() * 16, "a message index"));
    for (const auto& [time_ns, offset] : entries) putU64(record, time_ns), putU64(record, offset);
    index.index_offsets.emplace_back(channel, offset_);
    write(mcapRecord(Opcode::kMessageIndex, record));
  }
  index.index_length = offset_ - indexes_start;
  chunk_indexes_.push_back(std::move(index));
  chunk_.clear();
  chunk_messages_.clear();
}

void McapWriter::addMetadata(std::string_view name, const McapMap& metadata) {
  requireOpen();
  closeChunk();
  std::string content;
  putString(content, name);
  putMap(content, metadata);
  const std::uint64_t offset = offset_;
  write(mcapRecord(Opcode::kMetadata, content));
  metadata_offsets_.emplace_back(offset, offset_ - offset);
  metadata_names_.emplace_back(name);
}

std::uint64_t McapWriter::messageCount(std::uint16_t channel_id) const {
  if (channel_id == 0 || channel_id > channels_) throw std::out_of_range("McapWriter: no such channel");
  return message_counts_[channel_id - 1];
}

void McapWriter::finish() {
  requireOpen();
  closeChunk();
  std::string data_end;
  putU32(data_end, data_crc_);  // every byte from the file's start up to Data End
  write(mcapRecord(Opcode::kDataEnd, data_end));

  // The summary, grouped by opcode, each group located by a Summary Offset record; kept to
  // take its CRC.
  const std::uint64_t summary_start = offset_;
  std::string summary;
  std::vector<std::pair<Opcode, std::pair<std::uint64_t, std::uint64_t>>> groups;
  const auto group = [&](Opcode opcode, const std::string& records) {
    if (records.empty()) return;
    groups.push_back({opcode, {summary_start + summary.size(), records.size()}});
    summary += records;
  };
  group(Opcode::kSchema, schema_records_);
  group(Opcode::kChannel, channel_records_);
  {
    std::string statistics;
    putU64(statistics, messages_);
    putU16(statistics, schemas_);
    putU32(statistics, channels_);
    putU32(statistics, 0);  // attachments
    putU32(statistics, static_cast<std::uint32_t>(metadata_offsets_.size()));
    putU32(statistics, static_cast<std::uint32_t>(chunk_indexes_.size()));
    putU64(statistics, messages_ ? first_ns_ : 0);
    putU64(statistics, messages_ ? last_ns_ : 0);
    std::string counts;
    for (std::uint16_t id = 1; id <= channels_; ++id) putU16(counts, id), putU64(counts, message_counts_[id - 1]);
    putU32(statistics, narrowLength(counts.size(), "the channel message counts"));
    statistics += counts;
    group(Opcode::kStatistics, mcapRecord(Opcode::kStatistics, statistics));  // after the channels it counts
  }
  std::string metadata_indexes;
  for (std::size_t i = 0; i < metadata_offsets_.size(); ++i) {
    std::string content;
    putU64(content, metadata_offsets_[i].first);
    putU64(content, metadata_offsets_[i].second);
    putString(content, metadata_names_[i]);
    metadata_indexes += mcapRecord(Opcode::kMetadataIndex, content);
  }
  group(Opcode::kMetadataIndex, metadata_indexes);
  std::string chunk_indexes;
  for (const ChunkIndex& index : chunk_indexes_) {
    std::string content;
    putU64(content, index.start_ns);
    putU64(content, index.end_ns);
    putU64(content, index.offset);
    putU64(content, index.length);
    std::string offsets;
    for (const auto& [channel, offset] : index.index_offsets) putU16(offsets, channel), putU64(offsets, offset);
    putU32(content, narrowLength(offsets.size(), "a chunk's message index offsets"));
    content += offsets;
    putU64(content, index.index_length);
    putString(content, "");
    putU64(content, index.records_size);  // compressed size: stored as is
    putU64(content, index.records_size);
    chunk_indexes += mcapRecord(Opcode::kChunkIndex, content);
  }
  group(Opcode::kChunkIndex, chunk_indexes);

  const std::uint64_t summary_offset_start = summary_start + summary.size();
  for (const auto& [opcode, span] : groups) {
    std::string content;
    content += static_cast<char>(opcode);
    putU64(content, span.first);
    putU64(content, span.second);
    summary += mcapRecord(Opcode::kSummaryOffset, content);
  }
  // The footer; its CRC covers the summary through the footer's summary_offset_start.
  std::string footer_fields;
  putU64(footer_fields, summary_start);
  putU64(footer_fields, summary_offset_start);
  std::string footer = mcapRecord(Opcode::kFooter, footer_fields + std::string(4, '\0'));
  footer.resize(footer.size() - 4);
  putU32(footer, crc32(footer, crc32(summary)));
  write(summary);
  write(footer);
  write(std::string_view(kMcapMagic, kMagicBytes));
  finished_ = true;
}

}  // namespace coni::exporter
