// The link room (link/, docs/link.md) with real sockets and a pseudo-terminal, loopback only:
// URLs, UDP in both directions, the endpoint's framing and parsing, a serial line. Every UDP
// test listens on port 0 and reads the port back, so tests running in parallel cannot collide.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/time.h>
#include <unistd.h>

#include <cstring>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "coni/common/error.hpp"
#include "coni/link/endpoint.hpp"
#include "coni/link/link.hpp"
#include "coni/link/url.hpp"
#include "coni/mavlink/codec.hpp"
#include "coni/mavlink/parser.hpp"

namespace coni::link {
namespace {

using Bytes = std::vector<std::uint8_t>;
using AllMessages = std::tuple<mavlink::Heartbeat, mavlink::SetAttitudeTarget, mavlink::AttitudeQuaternion,
                               mavlink::HighresImu, mavlink::Odometry, mavlink::Timesync, mavlink::CommandLong,
                               mavlink::CommandAck, mavlink::Statustext>;

template <class F>
void forEachMessage(F&& f) {
  std::apply([&](auto... message) { (f(message), ...); }, AllMessages{});
}

template <class Message>
Bytes encoded(const Message& message, mavlink::FrameHeader header = {}) {
  Bytes out(mavlink::kMaxFrameBytes);
  out.resize(mavlink::encode(message, header, out));
  return out;
}

// A message with random field values: a random payload read as the message.
template <class Message>
Message randomMessage(std::mt19937_64& random) {
  const mavlink::MessageInfo& info = *mavlink::findMessage(Message::kId);
  mavlink::Frame frame;
  frame.header = {.message_id = Message::kId, .payload_length = info.full_length};
  for (std::size_t i = 0; i < info.full_length; ++i) frame.payload[i] = static_cast<std::uint8_t>(random());
  Message message;
  mavlink::decode(frame, message);
  return message;
}

std::string loopback(const char* scheme, std::uint16_t port) {
  return std::string(scheme) + "://127.0.0.1:" + std::to_string(port);
}

// Polls until `until` holds or 2 s pass (a loopback datagram takes microseconds; the bound only
// keeps a broken test from hanging).
template <class OnFrame, class Until>
void pollUntil(Endpoint& endpoint, OnFrame&& on_frame, Until&& until) {
  const double deadline_s = monotonicNow_s() + 2.0;
  while (!until() && monotonicNow_s() < deadline_s) {
    endpoint.waitReadable(deadline_s);
    endpoint.poll(on_frame);
  }
}

std::string errorOf(const std::string& text) {
  try {
    parseLinkUrl(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(LinkUrl, ParsesTheThreeKinds) {
  const LinkUrl in = parseLinkUrl("udpin://0.0.0.0:14540");
  EXPECT_EQ(in.kind, LinkKind::UdpIn);
  EXPECT_EQ(in.ipv4, (std::array<std::uint8_t, 4>{0, 0, 0, 0}));
  EXPECT_EQ(in.port, 14540);
  const LinkUrl out = parseLinkUrl("udpout://192.168.1.255:14580");
  EXPECT_EQ(out.kind, LinkKind::UdpOut);
  EXPECT_EQ(out.ipv4, (std::array<std::uint8_t, 4>{192, 168, 1, 255}));
  EXPECT_EQ(out.port, 14580);
  EXPECT_EQ(parseLinkUrl("udpout://localhost:14580").ipv4, (std::array<std::uint8_t, 4>{127, 0, 0, 1}));
  EXPECT_EQ(parseLinkUrl("udpin://127.0.0.1:0").port, 0);  // any free port
  const LinkUrl serial = parseLinkUrl("serial:///dev/ttyUSB0:921600");
  EXPECT_EQ(serial.kind, LinkKind::Serial);
  EXPECT_EQ(serial.device, "/dev/ttyUSB0");
  EXPECT_EQ(serial.baud, 921600u);
  // The baud is what follows the last ':', so a device name may hold one.
  EXPECT_EQ(parseLinkUrl("serial:///dev/serial/by-id/usb-PX4:1-if00:57600").device, "/dev/serial/by-id/usb-PX4:1-if00");
}

TEST(LinkUrl, RefusesBadTextNamingTheUrlAndWhatIsWrong) {
  EXPECT_EQ(errorOf("udpin://1.2.3:14540"), "link 'udpin://1.2.3:14540': not an IPv4 address: '1.2.3'");
  const std::pair<const char*, const char*> bad[] = {
      {"udpin://256.0.0.1:14540", "not an IPv4 address"},
      {"udpin://01.2.3.4:14540", "not an IPv4 address"},  // a leading zero: octal to some readers
      {"udpin://1.2.3.4.5:14540", "not an IPv4 address"},
      {"udpin://px4.local:14540", "not an IPv4 address"},  // no resolver
      {"udpin://1.2.3.4:65536", "not a port"},
      {"udpin://1.2.3.4:-1", "not a port"},
      {"udpin://1.2.3.4:", "not a port"},
      {"udpin://1.2.3.4", "no port"},
      {"udpout://1.2.3.4:0", "port 0"},
      {"udpout://0.0.0.0:14540", "address 0.0.0.0"},
      {"serial:///dev/ttyUSB0:921601", "not a standard baud rate"},
      {"serial:///dev/ttyUSB0", "no baud rate"},
      {"serial://:115200", "no device"},
      {"tcp://1.2.3.4:5760", "unknown scheme 'tcp'"},
      {"14540", "not a link URL"},
  };
  for (const auto& [text, what] : bad) {
    const std::string error = errorOf(text);
    EXPECT_NE(error.find(std::string("link '") + text + "'"), std::string::npos) << error;
    EXPECT_NE(error.find(what), std::string::npos) << text << ": " << error;
  }
  // A control character in the URL is shown escaped: the message stays one line.
  EXPECT_EQ(errorOf("udpin://1.2.3.4:1\n"), "link 'udpin://1.2.3.4:1\\n': not a port (0 to 65535): '1\\n'");
}

TEST(LinkUdp, OpeningFailuresNameTheUrlAndTheSystemsReason) {
  Link first(parseLinkUrl("udpin://127.0.0.1:0"));
  const std::string taken = loopback("udpin", first.localPort());
  try {
    Link second(parseLinkUrl(taken));
    FAIL() << "a port in use was bound twice";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "link '" + taken + "': cannot listen there: " + std::strerror(EADDRINUSE));
  }
  EXPECT_THROW(Link(parseLinkUrl("serial:///nonexistent/tty:115200")), InputError);
  try {
    Link(parseLinkUrl("serial:///dev/null:115200"));
    FAIL() << "/dev/null opened as a serial line";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/null is not a serial line"), std::string::npos) << e.what();
  }
}

TEST(LinkUdp, LinksAreNonBlockingAndCloseOnExec) {
  Link link(parseLinkUrl("udpin://127.0.0.1:0"));
  EXPECT_NE(::fcntl(link.fd(), F_GETFL) & O_NONBLOCK, 0);
  EXPECT_NE(::fcntl(link.fd(), F_GETFD) & FD_CLOEXEC, 0);
  std::uint8_t buffer[64];
  EXPECT_EQ(link.receive(buffer), 0u);  // nothing waits: returns at once
}

TEST(LinkUdp, UdpinHasNoPeerUntilOneSendsThenRepliesToTheLastSender) {
  Link server(parseLinkUrl("udpin://127.0.0.1:0"));
  const std::uint8_t hello[] = {1, 2, 3};
  EXPECT_FALSE(server.hasPeer());
  EXPECT_FALSE(server.send(hello));
  EXPECT_EQ(server.counters().sends_without_peer, 1u);
  Link a(parseLinkUrl(loopback("udpout", server.localPort())));
  Link b(parseLinkUrl(loopback("udpout", server.localPort())));
  ASSERT_NE(a.localPort(), b.localPort());
  std::uint8_t buffer[16];
  auto receiveOne = [&](Link& link) {
    const double deadline_s = monotonicNow_s() + 2.0;
    std::size_t n = 0;
    while (n == 0 && monotonicNow_s() < deadline_s) n = link.receive(buffer);
    return n;
  };
  ASSERT_TRUE(a.send(hello));
  EXPECT_EQ(receiveOne(server), 3u);
  EXPECT_TRUE(server.hasPeer());
  const std::uint8_t to_a[] = {0xA};
  ASSERT_TRUE(server.send(to_a));
  ASSERT_EQ(receiveOne(a), 1u);
  EXPECT_EQ(buffer[0], 0xA);
  ASSERT_TRUE(b.send(hello));  // b sent last: replies go to b now
  EXPECT_EQ(receiveOne(server), 3u);
  const std::uint8_t to_b[] = {0xB};
  ASSERT_TRUE(server.send(to_b));
  ASSERT_EQ(receiveOne(b), 1u);
  EXPECT_EQ(buffer[0], 0xB);
  EXPECT_EQ(a.receive(buffer), 0u);  // a got nothing more
  EXPECT_EQ(server.counters().datagrams_in, 2u);
  EXPECT_EQ(server.counters().bytes_in, 6u);
  EXPECT_EQ(server.counters().datagrams_out, 2u);
  EXPECT_EQ(server.counters().bytes_out, 2u);
  EXPECT_EQ(server.counters().send_failures, 0u);
}

TEST(LinkUdp, ADatagramLongerThanTheBufferIsCountedAsTruncated) {
  Link server(parseLinkUrl("udpin://127.0.0.1:0"));
  Link client(parseLinkUrl(loopback("udpout", server.localPort())));
  const Bytes datagram(100, 7);
  ASSERT_TRUE(client.send(datagram));
  std::uint8_t small[40];
  std::size_t n = 0;
  const double deadline_s = monotonicNow_s() + 2.0;
  while (n == 0 && monotonicNow_s() < deadline_s) n = server.receive(small);
  EXPECT_EQ(n, sizeof small);
  EXPECT_EQ(server.counters().truncated_datagrams, 1u);
}

TEST(LinkEndpoint, TwoEndpointsOverUdpExchangeEveryMessageDecodedEqual) {
  const LinkUrl in_url = parseLinkUrl("udpin://127.0.0.1:0");
  Endpoint vehicle(std::span(&in_url, 1), 1, 1);
  const LinkUrl out_url = parseLinkUrl(loopback("udpout", vehicle.link(0).localPort()));
  Endpoint onboard(std::span(&out_url, 1), 42, 191);
  std::mt19937_64 random(77);
  int exchanged = 0;
  forEachMessage([&](auto prototype) {
    using Message = decltype(prototype);
    for (int trial = 0; trial < 20; ++trial) {
      // Onboard (udpout) to the vehicle (udpin), and the vehicle's reply back to its sender.
      for (const bool from_onboard : {true, false}) {
        Endpoint& from = from_onboard ? onboard : vehicle;
        Endpoint& to = from_onboard ? vehicle : onboard;
        const Message sent = randomMessage<Message>(random);
        ASSERT_TRUE(from.send(sent)) << Message::kName;
        bool got = false;
        pollUntil(
            to,
            [&](const mavlink::Frame& frame, std::size_t link_index, double arrival_s) {
              EXPECT_EQ(link_index, 0u);
              EXPECT_GT(arrival_s, 0.0);
              EXPECT_EQ(frame.header.system_id, from.systemId());
              EXPECT_EQ(frame.header.component_id, from.componentId());
              Message back;
              ASSERT_TRUE(mavlink::decode(frame, back)) << Message::kName;
              // Equal field for field: the same encoding, byte for byte (floats by their bits).
              EXPECT_EQ(encoded(back), encoded(sent)) << Message::kName;
              got = true;
            },
            [&] { return got; });
        ASSERT_TRUE(got) << Message::kName;
        ++exchanged;
      }
    }
  });
  EXPECT_EQ(exchanged, 9 * 20 * 2);
  // One sequence counter each, one frame a datagram: nothing lost, no garbage.
  for (Endpoint* endpoint : {&vehicle, &onboard}) {
    const mavlink::ParserStats& s = endpoint->parserStats(0);
    EXPECT_EQ(s.frames, 180u);
    EXPECT_EQ(s.garbage_bytes, 0u);
    EXPECT_EQ(s.sequence_gaps, 0u);
    EXPECT_EQ(endpoint->link(0).counters().datagrams_in, 180u);
  }
}

TEST(LinkEndpoint, GarbageTruncatedFramesAndBadChecksumsAreCountedAndDropped) {
  const LinkUrl in_url = parseLinkUrl("udpin://127.0.0.1:0");
  Endpoint vehicle(std::span(&in_url, 1), 1, 1);
  Link raw(parseLinkUrl(loopback("udpout", vehicle.link(0).localPort())));
  std::mt19937_64 random(78);
  Bytes datagram;
  std::size_t garbage = 0;
  const auto append = [&](const Bytes& bytes) { datagram.insert(datagram.end(), bytes.begin(), bytes.end()); };
  std::uint8_t sequence = 0;
  const auto heartbeat = [&] { return encoded(mavlink::Heartbeat{.custom_mode = sequence}, {.sequence = sequence++, .system_id = 1, .component_id = 1}); };
  for (int i = 0; i < 7; ++i) datagram.push_back(static_cast<std::uint8_t>(0x10 + i));  // garbage
  garbage += 7;
  append(heartbeat());
  Bytes bad = heartbeat();
  bad[12] ^= 0xFF;  // a checksum error: the whole frame is garbage
  append(bad);
  garbage += bad.size();
  append(heartbeat());
  Bytes cut = encoded(mavlink::Odometry{.time_usec = 5, .x_m = 1.0f}, {.sequence = sequence++});
  cut.resize(cut.size() - 20);  // truncated: the frame after it shows it short
  append(cut);
  garbage += cut.size();
  append(heartbeat());
  // A SYS_STATUS (not decoded, in the common table): checked and skipped whole.
  Bytes sys_status = {mavlink::kMagicV2, 31, 0, 0, sequence++, 1, 1, 1, 0, 0};
  for (int i = 0; i < 31; ++i) sys_status.push_back(static_cast<std::uint8_t>(random()));
  std::uint16_t crc = mavlink::crc16Mcrf4xx(std::span(sys_status.data() + 1, sys_status.size() - 1));
  const std::uint8_t crc_extra = mavlink::findCommonMessage(1)->crc_extra;
  crc = mavlink::crc16Mcrf4xx(std::span(&crc_extra, 1), crc);
  sys_status.push_back(static_cast<std::uint8_t>(crc));
  sys_status.push_back(static_cast<std::uint8_t>(crc >> 8));
  append(sys_status);
  append(heartbeat());
  ASSERT_TRUE(raw.send(datagram));
  int heartbeats = 0;
  pollUntil(
      vehicle, [&](const mavlink::Frame& frame, std::size_t, double) { heartbeats += frame.header.message_id == 0; },
      [&] { return vehicle.parserStats(0).bytes == datagram.size(); });
  const mavlink::ParserStats& s = vehicle.parserStats(0);
  EXPECT_EQ(heartbeats, 4);
  EXPECT_EQ(s.frames, 4u);
  EXPECT_EQ(s.other_frames, 1u);
  EXPECT_EQ(s.other_bytes, sys_status.size());
  EXPECT_EQ(s.garbage_bytes, garbage);
  // Two candidates refused: the corrupted frame (its checksum) and the cut one (whatever its
  // header, completed by the next frame's bytes, reads as).
  EXPECT_EQ(s.bad_checksum + s.unknown_message_id + s.bad_length + s.unsupported_incompat_flags, 2u);
  EXPECT_GE(s.bad_checksum, 1u);
  EXPECT_EQ(s.bytes, s.frame_bytes + s.other_bytes + s.skipped_bytes + s.garbage_bytes);
}

TEST(LinkEndpoint, WaitReadableTimesOutAtTheDeadlineAndWakesOnADatagram) {
  const LinkUrl in_url = parseLinkUrl("udpin://127.0.0.1:0");
  Endpoint vehicle(std::span(&in_url, 1), 1, 1);
  const double start_s = monotonicNow_s();
  EXPECT_FALSE(vehicle.waitReadable(start_s + 0.02));
  EXPECT_GE(monotonicNow_s(), start_s + 0.02);  // it waited (no upper bound: the machine may be slow)
  EXPECT_FALSE(vehicle.waitReadable(start_s - 1.0));  // a past deadline polls once
  Link raw(parseLinkUrl(loopback("udpout", vehicle.link(0).localPort())));
  ASSERT_TRUE(raw.send(encoded(mavlink::Heartbeat{})));
  EXPECT_TRUE(vehicle.waitReadable(monotonicNow_s() + 2.0));
}

volatile sig_atomic_t alarm_rang = 0;
void onAlarm(int) { alarm_rang = 1; }

TEST(LinkEndpoint, ASignalInterruptsWaitReadableSoThatItsFlagCanBeChecked) {
  const LinkUrl in_url = parseLinkUrl("udpin://127.0.0.1:0");
  Endpoint vehicle(std::span(&in_url, 1), 1, 1);
  struct sigaction action{}, previous{};
  action.sa_handler = onAlarm;  // no SA_RESTART: ppoll returns EINTR
  ASSERT_EQ(::sigaction(SIGALRM, &action, &previous), 0);
  alarm_rang = 0;
  itimerval timer{};
  timer.it_value.tv_usec = 50000;
  ASSERT_EQ(::setitimer(ITIMER_REAL, &timer, nullptr), 0);
  const double deadline_s = monotonicNow_s() + 30.0;
  const bool readable = vehicle.waitReadable(deadline_s);
  const double woke_s = monotonicNow_s();
  ::sigaction(SIGALRM, &previous, nullptr);
  EXPECT_FALSE(readable);
  EXPECT_EQ(alarm_rang, 1);
  EXPECT_LT(woke_s, deadline_s);  // woken by the signal, not the deadline
}

// A pseudo-terminal pair: the master is the far end of the serial line.
struct Pty {
  int master = -1;
  std::string slave;
  Pty() {
    master = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
    if (master < 0 || ::grantpt(master) != 0 || ::unlockpt(master) != 0) return;
    slave = ::ptsname(master);
    ::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK);
  }
  ~Pty() {
    if (master >= 0) ::close(master);
  }
};

TEST(LinkSerial, APseudoTerminalCarriesFramesBothWays) {
  Pty pty;
  ASSERT_FALSE(pty.slave.empty()) << "no pseudo-terminal";
  const LinkUrl url = parseLinkUrl("serial://" + pty.slave + ":115200");
  Endpoint onboard(std::span(&url, 1), 42, 191);
  std::mt19937_64 random(79);

  // Far end to us: frames of every message in one write, with garbage between them and a
  // byte 0x11 and 0x13 (XON/XOFF, which a line with software flow control would eat) and a CR
  // (which a cooked line would turn into LF).
  Bytes stream;
  std::vector<Bytes> frames;
  forEachMessage([&](auto prototype) {
    using Message = decltype(prototype);
    frames.push_back(encoded(randomMessage<Message>(random), {.sequence = static_cast<std::uint8_t>(frames.size()), .system_id = 1, .component_id = 1}));
    stream.insert(stream.end(), {0x11, 0x13, '\r', '\n'});
    stream.insert(stream.end(), frames.back().begin(), frames.back().end());
  });
  ASSERT_EQ(::write(pty.master, stream.data(), stream.size()), static_cast<ssize_t>(stream.size()));
  std::vector<Bytes> got;
  pollUntil(
      onboard,
      [&](const mavlink::Frame& frame, std::size_t, double) {
        forEachMessage([&](auto message) {
          if (mavlink::decode(frame, message)) got.push_back(encoded(message, frame.header));
        });
      },
      [&] { return got.size() == frames.size(); });
  EXPECT_EQ(got, frames);
  EXPECT_EQ(onboard.parserStats(0).garbage_bytes, 4u * frames.size());

  // Us to the far end: every message, read back from the master and parsed.
  std::vector<Bytes> sent;
  forEachMessage([&](auto prototype) {
    using Message = decltype(prototype);
    const Message message = randomMessage<Message>(random);
    ASSERT_TRUE(onboard.send(message));
    sent.push_back(encoded(message));
  });
  mavlink::Parser far;
  std::vector<Bytes> received;
  const double deadline_s = monotonicNow_s() + 2.0;
  while (received.size() < sent.size() && monotonicNow_s() < deadline_s) {
    std::uint8_t buffer[512];
    const ssize_t n = ::read(pty.master, buffer, sizeof buffer);
    if (n <= 0) continue;
    far.feed(std::span(buffer, static_cast<std::size_t>(n)), [&](const mavlink::Frame& frame) {
      EXPECT_EQ(frame.header.system_id, 42);
      EXPECT_EQ(frame.header.component_id, 191);
      forEachMessage([&](auto message) {
        if (mavlink::decode(frame, message)) received.push_back(encoded(message));
      });
    });
  }
  EXPECT_EQ(received, sent);
  EXPECT_EQ(far.stats().garbage_bytes, 0u);
  EXPECT_EQ(onboard.link(0).counters().datagrams_out, sent.size());
  EXPECT_EQ(onboard.link(0).counters().send_failures, 0u);
}

}  // namespace
}  // namespace coni::link
