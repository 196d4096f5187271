#pragma once
// A MAVLink endpoint (docs/link.md) over one or more links: our system and component ids, one
// outgoing sequence counter, one parser per link. Nothing allocates after construction: send
// encodes into a stack buffer, poll reads into a buffer made at construction.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <poll.h>

#include "coni/link/clock.hpp"
#include "coni/link/link.hpp"
#include "coni/mavlink/codec.hpp"
#include "coni/mavlink/parser.hpp"

namespace coni::link {

class Endpoint {
 public:
  static constexpr std::size_t kReceiveBytes = 65536;  // a whole UDP datagram
  static constexpr int kMaxReadsPerPoll = 64;          // per link, so that a flood cannot hold poll

  // Opens every link (InputError naming the URL when one cannot be opened).
  Endpoint(std::span<const LinkUrl> urls, std::uint8_t system_id, std::uint8_t component_id);

  // Encodes message once (one sequence number) and sends the frame on every link; true when
  // every link sent it.
  template <class Message>
  bool send(const Message& message) {
    std::uint8_t frame[mavlink::kMaxFrameBytes];
    const std::size_t size = encodeNext(message, frame);
    bool all = true;
    for (Link& link : links_) all = link.send(std::span<const std::uint8_t>(frame, size)) && all;
    return all;
  }
  // The same on one link alone (the sequence counter is shared: the other links see a gap).
  template <class Message>
  bool send(const Message& message, std::size_t link_index) {
    std::uint8_t frame[mavlink::kMaxFrameBytes];
    const std::size_t size = encodeNext(message, frame);
    return links_.at(link_index).send(std::span<const std::uint8_t>(frame, size));
  }

  // Reads what waits on every link without blocking (up to kMaxReadsPerPoll reads a link) and
  // calls on_frame(const mavlink::Frame&, std::size_t link_index, double arrival_s) for each
  // frame of the nine messages coni decodes, arrival_s the monotonic time of the read. The
  // frame is valid during the call only. Frames of other common messages are checked, skipped
  // and counted by the link's parser (ParserStats::other_frames), not handed out.
  template <class OnFrame>
  void poll(OnFrame&& on_frame) {
    for (std::size_t i = 0; i < links_.size(); ++i) {
      for (int read = 0; read < kMaxReadsPerPoll; ++read) {
        const std::size_t size = links_[i].receive(std::span<std::uint8_t>(buffer_.get(), kReceiveBytes));
        if (size == 0) break;
        const double arrival_s = monotonicNow_s();
        parsers_[i].feed(std::span<const std::uint8_t>(buffer_.get(), size),
                         [&](const mavlink::Frame& frame) { on_frame(frame, i, arrival_s); });
      }
    }
  }

  // Blocks until a link is readable (true) or the monotonic clock reaches deadline_s (false); a
  // deadline already past polls once. A signal interrupts it (false), so that the caller can
  // check the flag its handler set.
  bool waitReadable(double deadline_s);

  std::size_t linkCount() const { return links_.size(); }
  const Link& link(std::size_t index) const { return links_.at(index); }
  const mavlink::ParserStats& parserStats(std::size_t index) const { return parsers_.at(index).stats(); }
  std::uint8_t systemId() const { return system_id_; }
  std::uint8_t componentId() const { return component_id_; }

 private:
  template <class Message>
  std::size_t encodeNext(const Message& message, std::span<std::uint8_t> frame) {
    return mavlink::encode(message, {.sequence = sequence_++, .system_id = system_id_, .component_id = component_id_}, frame);
  }

  std::uint8_t system_id_;
  std::uint8_t component_id_;
  std::uint8_t sequence_ = 0;
  std::vector<Link> links_;
  std::vector<mavlink::Parser> parsers_;
  std::vector<pollfd> poll_fds_;
  std::unique_ptr<std::uint8_t[]> buffer_;
};

}  // namespace coni::link
