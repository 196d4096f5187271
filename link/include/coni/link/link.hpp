#pragma once
// One link (docs/link.md): a UDP socket or a serial line, non-blocking and close-on-exec.
// receive and send never block, allocate or throw; what goes wrong is counted.
#include <cstddef>
#include <cstdint>
#include <span>

#include "coni/link/url.hpp"

namespace coni::link {

struct LinkCounters {
  std::uint64_t bytes_in = 0;
  std::uint64_t datagrams_in = 0;       // UDP datagrams; for a serial line the reads that returned bytes
  std::uint64_t bytes_out = 0;
  std::uint64_t datagrams_out = 0;      // UDP datagrams; for a serial line the sends written whole
  std::uint64_t send_failures = 0;      // sends refused by the system, or written in part
  std::uint64_t sends_without_peer = 0; // udpin before any peer has sent: nothing to send to
  std::uint64_t receive_failures = 0;   // reads that failed (other than "nothing waits")
  std::uint64_t truncated_datagrams = 0;  // longer than the buffer given: the rest is lost
};

class Link {
 public:
  // Opens the socket or the device; throws InputError naming the URL and the system's reason
  // when it cannot (a port in use, a device that does not exist, ...).
  explicit Link(const LinkUrl& url);
  ~Link();
  Link(Link&& other) noexcept;
  Link& operator=(Link&& other) noexcept;
  Link(const Link&) = delete;
  Link& operator=(const Link&) = delete;

  // One datagram (UDP) or what is available (serial) into buffer; its length, 0 when nothing
  // waits. On udpin the datagram's sender becomes the peer that sends go to.
  std::size_t receive(std::span<std::uint8_t> buffer) noexcept;
  // The bytes as one datagram (UDP) or written whole (serial); false, counted, when not.
  bool send(std::span<const std::uint8_t> bytes) noexcept;

  int fd() const { return fd_; }  // for poll
  const LinkUrl& url() const { return url_; }
  const LinkCounters& counters() const { return counters_; }
  std::uint16_t localPort() const { return local_port_; }  // UDP: the bound port (udpin on port 0, udpout)
  bool hasPeer() const { return has_peer_; }               // where sends go is known

 private:
  LinkUrl url_;
  int fd_ = -1;
  std::uint16_t local_port_ = 0;
  bool has_peer_ = false;
  std::uint32_t peer_address_ = 0;  // network byte order
  std::uint16_t peer_port_ = 0;     // network byte order
  LinkCounters counters_;
};

}  // namespace coni::link
