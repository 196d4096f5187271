// The codec: one set of visitors over src/fields.hpp's field lists computes each message's
// lengths and CRC_EXTRA at compile time, writes its payload and reads it back.
#include "coni/mavlink/codec.hpp"

#include <array>
#include <bit>
#include <cstring>
#include <string_view>
#include <type_traits>

#include "fields.hpp"

namespace coni::mavlink {
namespace {

// The MAVLink type of a C++ member: its name (as the CRC_EXTRA spells it) and size.
template <class T>
struct Wire;
template <> struct Wire<std::uint8_t> { static constexpr std::string_view name = "uint8_t"; };
template <> struct Wire<std::int8_t> { static constexpr std::string_view name = "int8_t"; };
template <> struct Wire<std::uint16_t> { static constexpr std::string_view name = "uint16_t"; };
template <> struct Wire<std::uint32_t> { static constexpr std::string_view name = "uint32_t"; };
template <> struct Wire<std::int32_t> { static constexpr std::string_view name = "int32_t"; };
template <> struct Wire<std::uint64_t> { static constexpr std::string_view name = "uint64_t"; };
template <> struct Wire<std::int64_t> { static constexpr std::string_view name = "int64_t"; };
template <> struct Wire<float> { static constexpr std::string_view name = "float"; };
template <> struct Wire<char> { static constexpr std::string_view name = "char"; };

template <class T>
struct Shape {  // a scalar field
  using Element = T;
  static constexpr std::size_t count = 1;
  static constexpr bool array = false;
};
template <class T, std::size_t N>
struct Shape<std::array<T, N>> {
  using Element = T;
  static constexpr std::size_t count = N;
  static constexpr bool array = true;
};

constexpr std::uint16_t crcAccumulate(std::uint8_t byte, std::uint16_t crc) {
  std::uint8_t tmp = byte ^ static_cast<std::uint8_t>(crc & 0xFF);
  tmp = static_cast<std::uint8_t>(tmp ^ (tmp << 4));
  return static_cast<std::uint16_t>((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4));
}

constexpr std::uint16_t crcText(std::string_view text, std::uint16_t crc) {
  for (char c : text) crc = crcAccumulate(static_cast<std::uint8_t>(c), crc);
  return crc;
}

// Lengths, CRC_EXTRA and whether the base fields are in wire order (sizes never increasing).
struct Layout {
  std::size_t base_length = 0;
  std::size_t full_length = 0;
  std::uint16_t crc = 0xFFFF;
  std::size_t last_base_size = 8;
  bool sorted = true;
  bool in_extensions = false;

  constexpr void extensions() { in_extensions = true; }
  template <class T>
  constexpr void operator()(std::string_view name, const T&) {
    using S = Shape<T>;
    constexpr std::size_t size = sizeof(typename S::Element);
    full_length += size * S::count;
    if (in_extensions) return;  // extensions are not part of the CRC_EXTRA
    base_length += size * S::count;
    sorted = sorted && size <= last_base_size;
    last_base_size = size;
    crc = crcText(Wire<typename S::Element>::name, crc);
    crc = crcAccumulate(' ', crc);
    crc = crcText(name, crc);
    crc = crcAccumulate(' ', crc);
    if (S::array) crc = crcAccumulate(static_cast<std::uint8_t>(S::count), crc);
  }
};

template <class Message>
constexpr Layout layoutOf() {
  Layout layout;
  layout.crc = crcText(Message::kName, layout.crc);
  layout.crc = crcAccumulate(' ', layout.crc);
  const Message message{};
  detail::Fields<Message>::visit(message, layout);
  return layout;
}

template <class Message>
constexpr std::uint8_t crcExtraOf() {
  const std::uint16_t crc = layoutOf<Message>().crc;
  return static_cast<std::uint8_t>((crc & 0xFF) ^ (crc >> 8));
}

// The published CRC_EXTRA and payload lengths of common.xml (the generated C headers' _CRC,
// _MIN_LEN and _LEN): our field lists must reproduce them.
template <class Message>
constexpr bool matches(std::uint8_t crc_extra, std::size_t base_length, std::size_t full_length) {
  constexpr Layout layout = layoutOf<Message>();
  return layout.sorted && crcExtraOf<Message>() == crc_extra && layout.base_length == base_length &&
         layout.full_length == full_length && full_length <= kMaxPayloadBytes;
}
static_assert(matches<Heartbeat>(50, 9, 9));
static_assert(matches<SetAttitudeTarget>(49, 39, 51));
static_assert(matches<AttitudeQuaternion>(246, 32, 48));
static_assert(matches<HighresImu>(93, 62, 63));
static_assert(matches<Odometry>(91, 230, 233));
static_assert(matches<Timesync>(34, 16, 18));
static_assert(matches<CommandLong>(152, 33, 33));
static_assert(matches<CommandAck>(143, 3, 10));
static_assert(matches<Statustext>(83, 51, 54));

template <class Message>
constexpr MessageInfo infoOf() {
  constexpr Layout layout = layoutOf<Message>();
  return {Message::kId, Message::kName, crcExtraOf<Message>(), static_cast<std::uint8_t>(layout.base_length),
          static_cast<std::uint8_t>(layout.full_length)};
}

constexpr std::array kMessages{infoOf<Heartbeat>(),   infoOf<SetAttitudeTarget>(), infoOf<AttitudeQuaternion>(),
                               infoOf<HighresImu>(),  infoOf<Odometry>(),          infoOf<Timesync>(),
                               infoOf<CommandLong>(), infoOf<CommandAck>(),        infoOf<Statustext>()};

// Every message of the common message set, sorted by id (generated from mavlink-mappings by
// mavlink/tools/gen_common_table.mjs; mavlink_crosscheck checks it against the package).
constexpr MessageInfo kCommonMessages[] = {
#include "common_messages.inc"
};

constexpr bool sortedById() {
  for (std::size_t i = 1; i < std::size(kCommonMessages); ++i)
    if (kCommonMessages[i - 1].id >= kCommonMessages[i].id) return false;
  return true;
}
static_assert(sortedById(), "findCommonMessage's binary search needs the table sorted by id");

constexpr const MessageInfo* commonEntry(std::uint32_t id) {
  std::size_t low = 0, high = std::size(kCommonMessages);
  while (low < high) {
    const std::size_t middle = (low + high) / 2;
    if (kCommonMessages[middle].id < id) {
      low = middle + 1;
    } else {
      high = middle;
    }
  }
  return low < std::size(kCommonMessages) && kCommonMessages[low].id == id ? &kCommonMessages[low] : nullptr;
}

// The nine decoded messages, computed from their field lists, are the table's entries: the
// generated table and the hand-written field lists agree.
constexpr bool inCommonTable(const MessageInfo& info) {
  const MessageInfo* entry = commonEntry(info.id);
  return entry != nullptr && std::string_view(entry->name) == info.name && entry->crc_extra == info.crc_extra &&
         entry->base_length == info.base_length && entry->full_length == info.full_length;
}
constexpr bool allInCommonTable() {
  for (const MessageInfo& info : kMessages)
    if (!inCommonTable(info)) return false;
  return true;
}
static_assert(allInCommonTable());

template <class T>
std::uint64_t bitsOf(T value) {
  if constexpr (std::is_same_v<T, float>) {
    return std::bit_cast<std::uint32_t>(value);
  } else {
    return static_cast<std::uint64_t>(static_cast<std::make_unsigned_t<T>>(value));
  }
}

template <class T>
T fromBits(std::uint64_t bits) {
  if constexpr (std::is_same_v<T, float>) {
    return std::bit_cast<float>(static_cast<std::uint32_t>(bits));
  } else {
    return static_cast<T>(static_cast<std::make_unsigned_t<T>>(bits));
  }
}

struct Writer {
  std::uint8_t* out;
  constexpr void extensions() {}
  template <class T>
  void scalar(T value) {
    const std::uint64_t bits = bitsOf(value);
    for (std::size_t i = 0; i < sizeof(T); ++i) *out++ = static_cast<std::uint8_t>(bits >> (8 * i));
  }
  template <class T>
  void operator()(std::string_view, const T& value) {
    if constexpr (Shape<T>::array) {
      for (const auto& element : value) scalar(element);
    } else {
      scalar(value);
    }
  }
};

// Reads from the payload as sent; bytes past its length are zero (MAVLink 2's truncation).
struct Reader {
  const std::uint8_t* payload;
  std::size_t length;
  std::size_t at = 0;
  constexpr void extensions() {}
  template <class T>
  T scalar() {
    std::uint64_t bits = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i, ++at)
      if (at < length) bits |= static_cast<std::uint64_t>(payload[at]) << (8 * i);
    return fromBits<T>(bits);
  }
  template <class T>
  void operator()(std::string_view, T& value) {
    if constexpr (Shape<T>::array) {
      for (auto& element : value) element = scalar<typename Shape<T>::Element>();
    } else {
      value = scalar<T>();
    }
  }
};

}  // namespace

std::span<const MessageInfo> knownMessages() { return kMessages; }

std::span<const MessageInfo> commonMessages() { return kCommonMessages; }

const MessageInfo* findCommonMessage(std::uint32_t message_id) { return commonEntry(message_id); }

const MessageInfo* findMessage(std::uint32_t message_id) {
  for (const MessageInfo& info : kMessages)
    if (info.id == message_id) return &info;
  return nullptr;
}

std::uint16_t crc16Mcrf4xx(std::span<const std::uint8_t> bytes, std::uint16_t crc) {
  for (std::uint8_t byte : bytes) crc = crcAccumulate(byte, crc);
  return crc;
}

template <class Message>
std::size_t encode(const Message& message, const FrameHeader& header, std::span<std::uint8_t> out) {
  constexpr Layout layout = layoutOf<Message>();
  if (out.size() < kHeaderBytes + layout.full_length + kChecksumBytes) return 0;
  std::uint8_t* payload = out.data() + kHeaderBytes;
  Writer writer{payload};
  detail::Fields<Message>::visit(message, writer);
  std::size_t length = layout.full_length;
  while (length > 1 && payload[length - 1] == 0) --length;  // MAVLink 2 keeps the first byte
  out[0] = kMagicV2;
  out[1] = static_cast<std::uint8_t>(length);
  out[2] = 0;  // unsigned
  out[3] = header.compat_flags;
  out[4] = header.sequence;
  out[5] = header.system_id;
  out[6] = header.component_id;
  out[7] = static_cast<std::uint8_t>(Message::kId);
  out[8] = static_cast<std::uint8_t>(Message::kId >> 8);
  out[9] = static_cast<std::uint8_t>(Message::kId >> 16);
  std::uint16_t crc = crc16Mcrf4xx(out.subspan(1, kHeaderBytes - 1 + length));
  crc = crcAccumulate(crcExtraOf<Message>(), crc);
  out[kHeaderBytes + length] = static_cast<std::uint8_t>(crc);
  out[kHeaderBytes + length + 1] = static_cast<std::uint8_t>(crc >> 8);
  return kHeaderBytes + length + kChecksumBytes;
}

template <class Message>
bool decode(const Frame& frame, Message& message) {
  if (frame.header.message_id != Message::kId) return false;
  Reader reader{frame.payload, frame.header.payload_length};
  detail::Fields<Message>::visit(message, reader);
  return true;
}

#define CONI_MAVLINK_CODEC(Message)                                                                    \
  template std::size_t encode<Message>(const Message&, const FrameHeader&, std::span<std::uint8_t>); \
  template bool decode<Message>(const Frame&, Message&);
CONI_MAVLINK_CODEC(Heartbeat)
CONI_MAVLINK_CODEC(SetAttitudeTarget)
CONI_MAVLINK_CODEC(AttitudeQuaternion)
CONI_MAVLINK_CODEC(HighresImu)
CONI_MAVLINK_CODEC(Odometry)
CONI_MAVLINK_CODEC(Timesync)
CONI_MAVLINK_CODEC(CommandLong)
CONI_MAVLINK_CODEC(CommandAck)
CONI_MAVLINK_CODEC(Statustext)
#undef CONI_MAVLINK_CODEC

}  // namespace coni::mavlink
