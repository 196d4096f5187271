#include "coni/link/url.hpp"

#include <algorithm>
#include <charconv>

#include "coni/common/error.hpp"

namespace coni::link {
namespace {

constexpr std::uint32_t kStandardBauds[] = {1200,   2400,   4800,    9600,    19200,   38400,   57600,
                                            115200, 230400, 460800,  500000,  576000,  921600,  1000000,
                                            1152000, 1500000, 2000000, 2500000, 3000000, 3500000, 4000000};

[[noreturn]] void refuse(std::string_view text, const std::string& what) {
  throw InputError("link '" + escapeControl(text) + "': " + what);
}

// A decimal number without sign or leading zeros (so that "010" is not read as octal or
// decimal by surprise), at most max; false when it is none.
bool parseDecimal(std::string_view digits, std::uint32_t max, std::uint32_t& value) {
  if (digits.empty() || digits.size() > 10 || (digits.size() > 1 && digits[0] == '0')) return false;
  if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) return false;
  std::uint64_t v = 0;
  std::from_chars(digits.data(), digits.data() + digits.size(), v);
  if (v > max) return false;
  value = static_cast<std::uint32_t>(v);
  return true;
}

bool parseIpv4(std::string_view host, std::array<std::uint8_t, 4>& address) {
  if (host == "localhost") {
    address = {127, 0, 0, 1};
    return true;
  }
  for (std::size_t i = 0; i < 4; ++i) {
    const std::size_t dot = i < 3 ? host.find('.') : host.size();
    if (dot == std::string_view::npos) return false;
    std::uint32_t part = 0;
    if (!parseDecimal(host.substr(0, dot), 255, part)) return false;
    address[i] = static_cast<std::uint8_t>(part);
    host.remove_prefix(i < 3 ? dot + 1 : dot);
  }
  return host.empty();
}

}  // namespace

bool isStandardBaud(std::uint32_t baud) {
  return std::find(std::begin(kStandardBauds), std::end(kStandardBauds), baud) != std::end(kStandardBauds);
}

LinkUrl parseLinkUrl(std::string_view text) {
  LinkUrl url;
  url.text = std::string(text);
  const std::size_t scheme_end = text.find("://");
  if (scheme_end == std::string_view::npos)
    refuse(text, "not a link URL (udpin://IP:PORT, udpout://IP:PORT or serial://DEVICE:BAUD)");
  const std::string_view scheme = text.substr(0, scheme_end);
  const std::string_view rest = text.substr(scheme_end + 3);
  const std::size_t colon = rest.rfind(':');
  if (scheme == "udpin" || scheme == "udpout") {
    url.kind = scheme == "udpin" ? LinkKind::UdpIn : LinkKind::UdpOut;
    if (colon == std::string_view::npos) refuse(text, "no port (" + std::string(scheme) + "://IP:PORT)");
    const std::string_view host = rest.substr(0, colon);
    const std::string_view port = rest.substr(colon + 1);
    if (!parseIpv4(host, url.ipv4)) refuse(text, "not an IPv4 address: '" + escapeControl(host) + "'");
    std::uint32_t number = 0;
    if (!parseDecimal(port, 65535, number)) refuse(text, "not a port (0 to 65535): '" + escapeControl(port) + "'");
    url.port = static_cast<std::uint16_t>(number);
    if (url.kind == LinkKind::UdpOut) {
      if (url.port == 0) refuse(text, "port 0: udpout needs the port to send to");
      if (url.ipv4 == std::array<std::uint8_t, 4>{}) refuse(text, "address 0.0.0.0: udpout needs the address to send to");
    }
    return url;
  }
  if (scheme == "serial") {
    url.kind = LinkKind::Serial;
    if (colon == std::string_view::npos) refuse(text, "no baud rate (serial://DEVICE:BAUD)");
    url.device = std::string(rest.substr(0, colon));
    const std::string_view baud = rest.substr(colon + 1);
    if (url.device.empty()) refuse(text, "no device");
    if (!parseDecimal(baud, 4000000, url.baud) || !isStandardBaud(url.baud))
      refuse(text, "not a standard baud rate (1200 ... 115200, 230400, 460800, 500000, 576000, 921600, 1000000 ... 4000000): '" +
                       escapeControl(baud) + "'");
    return url;
  }
  refuse(text, "unknown scheme '" + escapeControl(scheme) + "' (udpin, udpout or serial)");
}

}  // namespace coni::link
