// The MAVLink stream parser (coni::mavlink::Parser): any bytes, fed whole or in chunks, give the
// same frames and counts; every fed byte is counted once; every frame handed out decodes as
// its message and re-encodes to a frame that parses back to the same header and payload, the
// very bytes of the input when the frame was sent truncated as coni sends it.
#include <algorithm>
#include <cstring>
#include <tuple>
#include <vector>

#include "coni/mavlink/codec.hpp"
#include "coni/mavlink/parser.hpp"
#include "fuzz_input.hpp"

namespace {

using namespace coni::mavlink;

using Messages = std::tuple<Heartbeat, SetAttitudeTarget, AttitudeQuaternion, HighresImu, Odometry, Timesync,
                            CommandLong, CommandAck, Statustext>;

// The frame decoded as its message and encoded again; empty if no message decodes it.
std::vector<std::uint8_t> reencoded(const Frame& frame) {
  std::vector<std::uint8_t> out(kMaxFrameBytes);
  std::size_t size = 0;
  std::apply([&](auto... message) { ((size = decode(frame, message) ? encode(message, frame.header, out) : size), ...); },
             Messages{});
  out.resize(size);
  return out;
}

bool sameFrame(const Frame& a, const Frame& b) {
  return a.header.sequence == b.header.sequence && a.header.system_id == b.header.system_id &&
         a.header.component_id == b.header.component_id && a.header.compat_flags == b.header.compat_flags &&
         a.header.message_id == b.header.message_id && std::memcmp(a.payload, b.payload, kMaxPayloadBytes) == 0;
}

bool sameStats(const ParserStats& a, const ParserStats& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<Frame> frames;
  Parser whole;
  whole.feed(std::span(data, size), [&](const Frame& frame) { frames.push_back(frame); });
  const ParserStats& s = whole.stats();
  if (s.bytes != size || s.bytes != s.frame_bytes + s.other_bytes + s.skipped_bytes + s.garbage_bytes + whole.pending())
    coni::fuzz::fail("the parser's byte counts do not add up");
  if (s.frames != frames.size()) coni::fuzz::fail("the parser counts frames it did not hand out");

  // The same bytes in chunks of 1..64 (sizes taken from the bytes themselves).
  Parser chunked;
  std::size_t index = 0;
  bool same = true;
  for (std::size_t at = 0; at < size;) {
    const std::size_t chunk = std::min<std::size_t>(size - at, 1 + data[at] % 64);
    chunked.feed(std::span(data + at, chunk), [&](const Frame& frame) {
      same = same && index < frames.size() && sameFrame(frame, frames[index]);
      ++index;
    });
    at += chunk;
  }
  if (!same || index != frames.size() || !sameStats(chunked.stats(), s) || chunked.pending() != whole.pending())
    coni::fuzz::fail("fed in chunks, the parser hands out other frames or counts");

  for (const Frame& frame : frames) {
    const std::vector<std::uint8_t> bytes = reencoded(frame);
    if (bytes.empty()) coni::fuzz::fail("a frame handed out decodes as none of the messages");
    Parser again;
    std::size_t count = 0;
    again.feed(bytes, [&](const Frame& back) { count += sameFrame(back, frame) ? 1 : 2; });
    if (count != 1) coni::fuzz::fail("a frame re-encoded does not parse back to itself");
    const bool sent_as_coni_sends = bytes.size() == kHeaderBytes + frame.header.payload_length + kChecksumBytes;
    if (sent_as_coni_sends && std::search(data, data + size, bytes.begin(), bytes.end()) == data + size)
      coni::fuzz::fail("a frame re-encoded is not the bytes it was read from");
  }
  return 0;
}
