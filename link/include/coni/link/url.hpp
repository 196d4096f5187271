#pragma once
// Where a link goes (docs/link.md), parsed from the text a user gives:
//   udpin://IP:PORT       listen on IP:PORT (0.0.0.0: every interface; PORT 0: any free port);
//                         replies go to whoever sent the last datagram
//   udpout://IP:PORT      send to IP:PORT; receive on the same socket, bound to a free port
//   serial://DEVICE:BAUD  a serial line, raw 8N1, at a standard termios rate (the baud is what
//                         follows the last ':', so serial:///dev/ttyUSB0:921600)
// IP is an IPv4 dotted quad or `localhost`, which means 127.0.0.1: no other names, so that
// opening a link never waits on a resolver.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace coni::link {

enum class LinkKind { UdpIn, UdpOut, Serial };

struct LinkUrl {
  LinkKind kind = LinkKind::UdpIn;
  std::string text;                      // as given, for messages
  std::array<std::uint8_t, 4> ipv4{};    // UDP: the address, most significant byte first
  std::uint16_t port = 0;                // UDP
  std::string device;                    // serial: the device's path
  std::uint32_t baud = 0;                // serial: bits per second
};

// Throws InputError naming the URL and what is wrong with it, e.g.
// "link 'udpin://1.2.3:14540': not an IPv4 address: '1.2.3'".
LinkUrl parseLinkUrl(std::string_view text);

// Whether baud is a rate the serial line can be set to (the termios rates 1200 to 4000000).
bool isStandardBaud(std::uint32_t baud);

}  // namespace coni::link
