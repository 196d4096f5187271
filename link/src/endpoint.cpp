#include "coni/link/endpoint.hpp"

#include <signal.h>

#include <cerrno>
#include <cmath>

namespace coni::link {

Endpoint::Endpoint(std::span<const LinkUrl> urls, std::uint8_t system_id, std::uint8_t component_id)
    : system_id_(system_id), component_id_(component_id), buffer_(new std::uint8_t[kReceiveBytes]) {
  links_.reserve(urls.size());
  for (const LinkUrl& url : urls) links_.emplace_back(url);
  parsers_.resize(links_.size());
  for (const Link& link : links_) poll_fds_.push_back({link.fd(), POLLIN, 0});
}

bool Endpoint::waitReadable(double deadline_s) {
  const double wait_s = std::max(0.0, deadline_s - monotonicNow_s());
  timespec timeout{};
  timeout.tv_sec = static_cast<time_t>(std::floor(wait_s));
  timeout.tv_nsec = static_cast<long>((wait_s - std::floor(wait_s)) * 1e9);
  if (timeout.tv_nsec > 999999999) timeout.tv_nsec = 999999999;
  for (pollfd& fd : poll_fds_) fd.revents = 0;
  // An error or a hang-up counts as readable: the next receive meets it and counts it.
  const int ready = ::ppoll(poll_fds_.data(), poll_fds_.size(), &timeout, nullptr);
  return ready > 0;
}

}  // namespace coni::link
