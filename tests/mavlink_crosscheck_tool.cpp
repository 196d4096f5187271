// coni's side of the MAVLink cross-check (mavlink/crosscheck/crosscheck.mjs, docs/mavlink.md).
//   decode               frames as hex on stdin (one a line), parsed as one stream; prints each
//                        frame's header and fields as a JSON line, then the parser's counts
//   encode SEED COUNT    COUNT messages of each kind with random fields; prints each one's
//                        fields and its frame as hex, a JSON line each
//   table                the compiled common message table (commonMessages()), a JSON line an
//                        entry
// Fields are printed under their common.xml names, each from its member by hand (not through
// the codec's field lists), so that a member bound to the wrong field shows. Floats print as
// their IEEE bits (exact), 64-bit integers as strings, STATUSTEXT's text as the hex of its bytes
// before the first NUL.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "coni/mavlink/codec.hpp"
#include "coni/mavlink/parser.hpp"

namespace {

using namespace coni::mavlink;

struct Json {
  std::string text = "{";
  bool finite = true;  // every float printed was finite
  void key(const char* name) {
    if (text.size() > 1) text += ',';
    text += '"';
    text += name;
    text += "\":";
  }
  void number(std::uint64_t value) { text += std::to_string(value); }
  void value(std::uint8_t v) { number(v); }
  void value(std::uint16_t v) { number(v); }
  void value(std::uint32_t v) { number(v); }
  void value(std::int8_t v) { text += std::to_string(v); }
  void value(std::int32_t v) { text += std::to_string(v); }
  void value(std::uint64_t v) { text += '"' + std::to_string(v) + '"'; }
  void value(std::int64_t v) { text += '"' + std::to_string(v) + '"'; }
  void value(float v) {
    finite = finite && std::isfinite(v);
    std::uint32_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    number(bits);
  }
  template <std::size_t N>
  void value(const std::array<float, N>& values) {
    text += '[';
    for (std::size_t i = 0; i < N; ++i) {
      if (i > 0) text += ',';
      value(values[i]);
    }
    text += ']';
  }
  void value(const std::array<char, 50>& chars) {
    static const char* digits = "0123456789abcdef";
    text += '"';
    for (const char c : chars) {
      if (c == '\0') break;
      text += digits[static_cast<unsigned char>(c) >> 4];
      text += digits[static_cast<unsigned char>(c) & 15];
    }
    text += '"';
  }
  template <class T>
  void field(const char* name, const T& v) {
    key(name);
    value(v);
  }
  std::string done() { return text + '}'; }
};

void fields(const Heartbeat& m, Json& j) {
  j.field("type", m.type);
  j.field("autopilot", m.autopilot);
  j.field("base_mode", m.base_mode);
  j.field("custom_mode", m.custom_mode);
  j.field("system_status", m.system_status);
  j.field("mavlink_version", m.mavlink_version);
}
void fields(const SetAttitudeTarget& m, Json& j) {
  j.field("time_boot_ms", m.time_boot_ms);
  j.field("target_system", m.target_system);
  j.field("target_component", m.target_component);
  j.field("type_mask", m.type_mask);
  j.field("q", m.q);
  j.field("body_roll_rate", m.body_roll_rate_radps);
  j.field("body_pitch_rate", m.body_pitch_rate_radps);
  j.field("body_yaw_rate", m.body_yaw_rate_radps);
  j.field("thrust", m.thrust_normalised);
  j.field("thrust_body", m.thrust_body_normalised);
}
void fields(const AttitudeQuaternion& m, Json& j) {
  j.field("time_boot_ms", m.time_boot_ms);
  j.field("q1", m.q1);
  j.field("q2", m.q2);
  j.field("q3", m.q3);
  j.field("q4", m.q4);
  j.field("rollspeed", m.rollspeed_radps);
  j.field("pitchspeed", m.pitchspeed_radps);
  j.field("yawspeed", m.yawspeed_radps);
  j.field("repr_offset_q", m.repr_offset_q);
}
void fields(const HighresImu& m, Json& j) {
  j.field("time_usec", m.time_usec);
  j.field("xacc", m.xacc_mps2);
  j.field("yacc", m.yacc_mps2);
  j.field("zacc", m.zacc_mps2);
  j.field("xgyro", m.xgyro_radps);
  j.field("ygyro", m.ygyro_radps);
  j.field("zgyro", m.zgyro_radps);
  j.field("xmag", m.xmag_gauss);
  j.field("ymag", m.ymag_gauss);
  j.field("zmag", m.zmag_gauss);
  j.field("abs_pressure", m.abs_pressure_hpa);
  j.field("diff_pressure", m.diff_pressure_hpa);
  j.field("pressure_alt", m.pressure_alt);
  j.field("temperature", m.temperature_degc);
  j.field("fields_updated", m.fields_updated);
  j.field("id", m.id);
}
void fields(const Odometry& m, Json& j) {
  j.field("time_usec", m.time_usec);
  j.field("frame_id", m.frame_id);
  j.field("child_frame_id", m.child_frame_id);
  j.field("x", m.x_m);
  j.field("y", m.y_m);
  j.field("z", m.z_m);
  j.field("q", m.q);
  j.field("vx", m.vx_mps);
  j.field("vy", m.vy_mps);
  j.field("vz", m.vz_mps);
  j.field("rollspeed", m.rollspeed_radps);
  j.field("pitchspeed", m.pitchspeed_radps);
  j.field("yawspeed", m.yawspeed_radps);
  j.field("pose_covariance", m.pose_covariance);
  j.field("velocity_covariance", m.velocity_covariance);
  j.field("reset_counter", m.reset_counter);
  j.field("estimator_type", m.estimator_type);
  j.field("quality", m.quality_percent);
}
void fields(const Timesync& m, Json& j) {
  j.field("tc1", m.tc1_ns);
  j.field("ts1", m.ts1_ns);
  j.field("target_system", m.target_system);
  j.field("target_component", m.target_component);
}
void fields(const CommandLong& m, Json& j) {
  j.field("target_system", m.target_system);
  j.field("target_component", m.target_component);
  j.field("command", m.command);
  j.field("confirmation", m.confirmation);
  j.field("param1", m.param1);
  j.field("param2", m.param2);
  j.field("param3", m.param3);
  j.field("param4", m.param4);
  j.field("param5", m.param5);
  j.field("param6", m.param6);
  j.field("param7", m.param7);
}
void fields(const CommandAck& m, Json& j) {
  j.field("command", m.command);
  j.field("result", m.result);
  j.field("progress", m.progress_percent);
  j.field("result_param2", m.result_param2);
  j.field("target_system", m.target_system);
  j.field("target_component", m.target_component);
}
void fields(const Statustext& m, Json& j) {
  j.field("severity", m.severity);
  j.field("text", m.text);
  j.field("id", m.id);
  j.field("chunk_seq", m.chunk_seq);
}

template <class Message>
std::string fieldsJson(const Message& message, bool* finite = nullptr) {
  Json json;
  fields(message, json);
  if (finite) *finite = json.finite;
  return json.done();
}

// The decoded frame as a JSON line; false if it is none of the nine.
template <class... Messages>
bool printFrame(const Frame& frame) {
  bool printed = false;
  auto one = [&](auto message) {
    if (printed || !decode(frame, message)) return;
    std::printf("{\"msg\":\"%s\",\"msgid\":%u,\"seq\":%u,\"sysid\":%u,\"compid\":%u,\"len\":%u,\"fields\":%s}\n",
                decltype(message)::kName, frame.header.message_id, frame.header.sequence, frame.header.system_id,
                frame.header.component_id, frame.header.payload_length, fieldsJson(message).c_str());
    printed = true;
  };
  (one(Messages{}), ...);
  return printed;
}

int decodeStdin() {
  std::vector<std::uint8_t> stream;
  std::string line;
  while (std::getline(std::cin, line)) {
    for (std::size_t i = 0; i + 1 < line.size(); i += 2) stream.push_back(static_cast<std::uint8_t>(std::stoul(line.substr(i, 2), nullptr, 16)));
  }
  Parser parser;
  bool all_printed = true;
  parser.feed(stream, [&](const Frame& frame) {
    all_printed = printFrame<Heartbeat, SetAttitudeTarget, AttitudeQuaternion, HighresImu, Odometry, Timesync,
                             CommandLong, CommandAck, Statustext>(frame) && all_printed;
  });
  const ParserStats& s = parser.stats();
  std::printf("{\"stats\":{\"bytes\":%llu,\"frames\":%llu,\"garbage_bytes\":%llu,\"bad_checksum\":%llu,"
              "\"unknown_message_id\":%llu,\"bad_length\":%llu,\"unsupported_incompat_flags\":%llu,\"pending\":%zu,"
              "\"sequence_gaps\":%llu,\"other_frames\":%llu,\"other_bytes\":%llu}}\n",
              static_cast<unsigned long long>(s.bytes), static_cast<unsigned long long>(s.frames),
              static_cast<unsigned long long>(s.garbage_bytes), static_cast<unsigned long long>(s.bad_checksum),
              static_cast<unsigned long long>(s.unknown_message_id), static_cast<unsigned long long>(s.bad_length),
              static_cast<unsigned long long>(s.unsupported_incompat_flags), parser.pending(),
              static_cast<unsigned long long>(s.sequence_gaps), static_cast<unsigned long long>(s.other_frames),
              static_cast<unsigned long long>(s.other_bytes));
  return all_printed ? 0 : 1;
}

// COUNT messages of one kind: random payload bytes read as the message (the tail zeroed in a
// third of them, to exercise truncation), floats finite (re-drawn), texts printable.
template <class Message>
void encodeRandom(std::mt19937_64& random, int count, std::uint8_t& sequence) {
  const MessageInfo& info = *findMessage(Message::kId);
  for (int n = 0; n < count; ++n) {
    Message message;
    std::string json;
    for (bool finite = false; !finite;) {
      Frame frame;
      frame.header = {.message_id = Message::kId, .payload_length = info.full_length};
      for (std::size_t i = 0; i < info.full_length; ++i) frame.payload[i] = static_cast<std::uint8_t>(random());
      if (n % 3 == 0) {
        const std::size_t zeros = random() % info.full_length;  // never all: one byte stays
        std::memset(frame.payload + info.full_length - zeros, 0, zeros);
        frame.payload[0] |= 1;  // an all-zero payload is sent as 1 byte by coni, 0 by node-mavlink
      }
      decode(frame, message);
      if constexpr (std::is_same_v<Message, Statustext>) {
        message.text.fill('\0');
        const std::size_t length = random() % 51;
        for (std::size_t i = 0; i < length; ++i) message.text[i] = static_cast<char>(' ' + random() % 95);
      }
      json = fieldsJson(message, &finite);
    }
    std::uint8_t out[kMaxFrameBytes];
    const FrameHeader header{.sequence = sequence++, .system_id = static_cast<std::uint8_t>(random()),
                             .component_id = static_cast<std::uint8_t>(random())};
    const std::size_t size = encode(message, header, out);
    std::string hex;
    char byte[3];
    for (std::size_t i = 0; i < size; ++i) {
      std::snprintf(byte, sizeof byte, "%02x", out[i]);
      hex += byte;
    }
    std::printf("{\"msg\":\"%s\",\"msgid\":%u,\"seq\":%u,\"sysid\":%u,\"compid\":%u,\"fields\":%s,\"frame\":\"%s\"}\n",
                Message::kName, Message::kId, header.sequence, header.system_id, header.component_id, json.c_str(),
                hex.c_str());
  }
}

}  // namespace

int printTable() {
  for (const MessageInfo& info : commonMessages())
    std::printf("{\"id\":%u,\"name\":\"%s\",\"crc_extra\":%u,\"base_length\":%u,\"full_length\":%u}\n", info.id,
                info.name, info.crc_extra, info.base_length, info.full_length);
  return 0;
}

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "table" && argc == 2) return printTable();
  if (mode == "decode" && argc == 2) return decodeStdin();
  if (mode == "encode" && argc == 4) {
    std::mt19937_64 random(std::stoull(argv[2]));
    const int count = std::stoi(argv[3]);
    std::uint8_t sequence = 0;
    encodeRandom<Heartbeat>(random, count, sequence);
    encodeRandom<SetAttitudeTarget>(random, count, sequence);
    encodeRandom<AttitudeQuaternion>(random, count, sequence);
    encodeRandom<HighresImu>(random, count, sequence);
    encodeRandom<Odometry>(random, count, sequence);
    encodeRandom<Timesync>(random, count, sequence);
    encodeRandom<CommandLong>(random, count, sequence);
    encodeRandom<CommandAck>(random, count, sequence);
    encodeRandom<Statustext>(random, count, sequence);
    return 0;
  }
  std::fprintf(stderr, "usage: %s decode < frames.hex | %s encode SEED COUNT | %s table\n", argv[0], argv[0], argv[0]);
  return 2;
}
