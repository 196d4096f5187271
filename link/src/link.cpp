#include "coni/link/link.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <utility>

#include "coni/common/error.hpp"

namespace coni::link {
namespace {

[[noreturn]] void refuse(const LinkUrl& url, const std::string& what, int error) {
  throw InputError("link '" + escapeControl(url.text) + "': " + what + ": " + std::strerror(error));
}

std::uint32_t addressOf(const std::array<std::uint8_t, 4>& ipv4) {
  return htonl((std::uint32_t{ipv4[0]} << 24) | (std::uint32_t{ipv4[1]} << 16) | (std::uint32_t{ipv4[2]} << 8) | ipv4[3]);
}

speed_t speedOf(std::uint32_t baud) {
  switch (baud) {
    case 1200: return B1200;
    case 2400: return B2400;
    case 4800: return B4800;
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 500000: return B500000;
    case 576000: return B576000;
    case 921600: return B921600;
    case 1000000: return B1000000;
    case 1152000: return B1152000;
    case 1500000: return B1500000;
    case 2000000: return B2000000;
    case 2500000: return B2500000;
    case 3000000: return B3000000;
    case 3500000: return B3500000;
    case 4000000: return B4000000;
    default: return B0;  // parseLinkUrl admits none other
  }
}

class Fd {  // closes on a throw while the link is being opened
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

int openUdp(const LinkUrl& url, std::uint16_t& local_port) {
  Fd fd(::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (fd.get() < 0) refuse(url, "cannot open a UDP socket", errno);
  sockaddr_in local{};
  local.sin_family = AF_INET;
  if (url.kind == LinkKind::UdpIn) {
    local.sin_addr.s_addr = addressOf(url.ipv4);
    local.sin_port = htons(url.port);
  } else {
    local.sin_addr.s_addr = htonl(INADDR_ANY);  // a free port, on every interface
  }
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0)
    refuse(url, url.kind == LinkKind::UdpIn ? "cannot listen there" : "cannot bind a local port", errno);
  socklen_t length = sizeof local;
  if (::getsockname(fd.get(), reinterpret_cast<sockaddr*>(&local), &length) != 0) refuse(url, "cannot read the bound port", errno);
  local_port = ntohs(local.sin_port);
  return fd.release();
}

int openSerial(const LinkUrl& url) {
  Fd fd(::open(url.device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
  if (fd.get() < 0) refuse(url, "cannot open " + escapeControl(url.device), errno);
  termios tty{};
  if (::tcgetattr(fd.get(), &tty) != 0) refuse(url, escapeControl(url.device) + " is not a serial line", errno);
  ::cfmakeraw(&tty);  // no echo, no line editing, no translation, 8 bits
  tty.c_cflag &= ~static_cast<tcflag_t>(PARENB | CSTOPB | CSIZE | CRTSCTS);
  tty.c_cflag |= CS8 | CLOCAL | CREAD;  // 8N1, ignore the modem lines
  tty.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);  // no software flow control
  tty.c_cc[VMIN] = 0;  // a read returns what is there, at once
  tty.c_cc[VTIME] = 0;
  const speed_t speed = speedOf(url.baud);
  if (::cfsetispeed(&tty, speed) != 0 || ::cfsetospeed(&tty, speed) != 0 || ::tcsetattr(fd.get(), TCSANOW, &tty) != 0)
    refuse(url, "cannot set " + escapeControl(url.device) + " to " + std::to_string(url.baud) + " baud 8N1", errno);
  ::tcflush(fd.get(), TCIOFLUSH);  // what waited before we opened it is stale
  return fd.release();
}

}  // namespace

Link::Link(const LinkUrl& url) : url_(url) {
  if (url_.kind == LinkKind::Serial) {
    fd_ = openSerial(url_);
  } else {
    fd_ = openUdp(url_, local_port_);
    if (url_.kind == LinkKind::UdpOut) {
      has_peer_ = true;
      peer_address_ = addressOf(url_.ipv4);
      peer_port_ = htons(url_.port);
    }
  }
}

Link::~Link() {
  if (fd_ >= 0) ::close(fd_);
}

Link::Link(Link&& other) noexcept
    : url_(std::move(other.url_)),
      fd_(std::exchange(other.fd_, -1)),
      local_port_(other.local_port_),
      has_peer_(other.has_peer_),
      peer_address_(other.peer_address_),
      peer_port_(other.peer_port_),
      counters_(other.counters_) {}

Link& Link::operator=(Link&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    url_ = std::move(other.url_);
    fd_ = std::exchange(other.fd_, -1);
    local_port_ = other.local_port_;
    has_peer_ = other.has_peer_;
    peer_address_ = other.peer_address_;
    peer_port_ = other.peer_port_;
    counters_ = other.counters_;
  }
  return *this;
}

std::size_t Link::receive(std::span<std::uint8_t> buffer) noexcept {
  if (buffer.empty()) return 0;
  if (url_.kind == LinkKind::Serial) {
    const ssize_t n = ::read(fd_, buffer.data(), buffer.size());
    if (n < 0) {
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) ++counters_.receive_failures;
      return 0;
    }
    if (n > 0) {
      counters_.bytes_in += static_cast<std::uint64_t>(n);
      ++counters_.datagrams_in;
    }
    return static_cast<std::size_t>(n);
  }
  sockaddr_in from{};
  socklen_t from_length = sizeof from;
  // MSG_TRUNC: the datagram's real length, so that a cut one is counted.
  const ssize_t n = ::recvfrom(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT | MSG_TRUNC,
                               reinterpret_cast<sockaddr*>(&from), &from_length);
  if (n < 0) {
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) ++counters_.receive_failures;
    return 0;
  }
  std::size_t length = static_cast<std::size_t>(n);
  if (length > buffer.size()) {
    ++counters_.truncated_datagrams;
    length = buffer.size();
  }
  ++counters_.datagrams_in;
  counters_.bytes_in += length;
  if (url_.kind == LinkKind::UdpIn && from.sin_family == AF_INET) {
    has_peer_ = true;
    peer_address_ = from.sin_addr.s_addr;
    peer_port_ = from.sin_port;
  }
  return length;
}

bool Link::send(std::span<const std::uint8_t> bytes) noexcept {
  if (url_.kind == LinkKind::Serial) {
    std::size_t written = 0;
    while (written < bytes.size()) {
      const ssize_t n = ::write(fd_, bytes.data() + written, bytes.size() - written);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;  // the output buffer is full (EAGAIN) or the line failed
      written += static_cast<std::size_t>(n);
    }
    counters_.bytes_out += written;
    if (written < bytes.size()) {
      ++counters_.send_failures;
      return false;
    }
    ++counters_.datagrams_out;
    return true;
  }
  if (!has_peer_) {
    ++counters_.sends_without_peer;
    return false;
  }
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = peer_address_;
  to.sin_port = peer_port_;
  ssize_t n;
  do {
    n = ::sendto(fd_, bytes.data(), bytes.size(), MSG_DONTWAIT | MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  } while (n < 0 && errno == EINTR);
  if (n != static_cast<ssize_t>(bytes.size())) {
    ++counters_.send_failures;
    return false;
  }
  ++counters_.datagrams_out;
  counters_.bytes_out += bytes.size();
  return true;
}

}  // namespace coni::link
