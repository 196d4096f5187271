#include "coni/vehicle_sim/runner.hpp"

#include <poll.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "coni/common/error.hpp"
#include "coni/common/random.hpp"
#include "coni/link/clock.hpp"
#include "coni/mavlink/codec.hpp"
#include "coni/px4/wire_frames.hpp"
#include "coni/sim/seed_streams.hpp"

namespace coni::vehicle_sim {
namespace {

constexpr std::size_t kReceiveBytes = 65536;
constexpr int kMaxReadsPerTurn = 256;  // so that a flood from the peer cannot hold the world back
constexpr std::size_t kGarbageBytes = 40;

// One sequence counter per sender (system, component), as each of the three systems has its
// own and a receiver follows each sender's apart (a forwarded frame gets one of its sender's).
class Framer {
 public:
  Framer() : sequence_(256 * 256, 0) {}
  template <class Message>
  std::size_t frame(const Message& message, std::uint8_t system, std::uint8_t component, std::span<std::uint8_t> out) {
    std::uint8_t& sequence = sequence_[system * 256u + component];
    return mavlink::encode(message, {.sequence = sequence++, .system_id = system, .component_id = component}, out);
  }

 private:
  std::vector<std::uint8_t> sequence_;
};

struct Injector {
  Injection spec;
  double next_s = 0.0;
  std::uint64_t count = 0;
};

}  // namespace

const char* injectionKindName(InjectionKind kind) {
  switch (kind) {
    case InjectionKind::kGarbage: return "garbage";
    case InjectionKind::kBadChecksum: return "bad-checksum";
    case InjectionKind::kWrongSystem: return "wrong-system";
    case InjectionKind::kStaleStamp: return "stale-stamp";
    case InjectionKind::kFlood: return "flood";
  }
  return "unknown";
}

Injection parseInjection(std::string_view text, const std::string& option) {
  const std::string known = "garbage, bad-checksum, wrong-system, stale-stamp, flood";
  const std::size_t colon = text.find(':');
  // Appended, not '+': GCC 12 warns falsely (-Wrestrict) on "'" + a temporary string.
  std::string quoted = "'";
  quoted += escapeControl(text);
  quoted += "'";
  if (colon == std::string_view::npos)
    throw InputError("option '" + option + "': expected KIND:RATE (KIND one of " + known + ", RATE in Hz), got " + quoted);
  const std::string kind(text.substr(0, colon)), rate(text.substr(colon + 1));
  Injection injection;
  bool found = false;
  for (InjectionKind k : kInjectionKinds)
    if (kind == injectionKindName(k)) {
      injection.kind = k;
      found = true;
    }
  if (!found) throw InputError("option '" + option + "': unknown kind in " + quoted + " (known: " + known + ")");
  char* end = nullptr;
  injection.rate_hz = std::strtod(rate.c_str(), &end);
  if (rate.empty() || *end != '\0' || !(injection.rate_hz > 0.0 && injection.rate_hz <= 100000.0))
    throw InputError("option '" + option + "': the rate in " + quoted + " must be a number in (0, 100000] Hz");
  return injection;
}

double unixNow_s() {
  timespec now{};
  clock_gettime(CLOCK_REALTIME, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

RunStats run(VehicleSimulation& simulation, link::Link& link, const RunOptions& options, const volatile std::sig_atomic_t* stop) {
  if (!(options.duration_s > 0.0 && options.duration_s <= 3600.0))
    throw std::invalid_argument("vehicle_sim::run: duration_s must be in (0, 3600]");
  RunStats stats;
  stats.injected.assign(std::size(kInjectionKinds), 0);
  stats.start_monotonic_s = link::monotonicNow_s() - simulation.time_s();
  simulation.setUnixAtStart_s(unixNow_s() - simulation.time_s());
  stats.unix_at_start_s = simulation.options().unix_at_start_s;
  const double t0 = stats.start_monotonic_s;
  std::vector<std::uint8_t> buffer(kReceiveBytes);
  mavlink::Parser parser;
  Framer framer;
  RandomStream random(deriveSeed(options.seed, sim::seed_streams::kVehicleSimInjections));
  std::vector<Injector> injectors;
  for (const Injection& injection : options.injections) injectors.push_back({injection, 1.0 / injection.rate_hz, 0});

  std::uint8_t frame[mavlink::kMaxFrameBytes];
  const auto sendBytes = [&](std::span<const std::uint8_t> bytes) {
    if (link.send(bytes)) ++stats.datagrams_sent;
    else ++stats.send_failures;
  };
  const auto sendOutgoing = [&] {
    for (const Outgoing& o : simulation.takeOutgoing()) {
      const std::size_t size =
          std::visit([&](const auto& message) { return framer.frame(message, o.system_id, o.component_id, frame); }, o.message);
      sendBytes(std::span<const std::uint8_t>(frame, size));
    }
  };
  // A relative ODOMETRY 1 m off the truth, which coni must not take: what the injections wrap.
  const auto poisoned = [&](double stamp_s) {
    mpc::RelativeState state = simulation.simulator().trueRelativeState();
    state.p_N_m.z() += 1.0;
    const auto usec = static_cast<std::uint64_t>(std::llround((stats.unix_at_start_s + stamp_s) * 1e6));
    return px4::odometryFromRelativeState(state, usec);
  };
  const auto inject = [&](Injector& injector, double t) {
    switch (injector.spec.kind) {
      case InjectionKind::kGarbage: {
        std::uint8_t bytes[kGarbageBytes];
        for (std::uint8_t& b : bytes) b = static_cast<std::uint8_t>(random.uniform(0.0, 256.0));
        bytes[0] = mavlink::kMagicV2;  // a frame's start, so that the parser tries it
        sendBytes(bytes);
        break;
      }
      case InjectionKind::kBadChecksum: {
        const std::size_t size = framer.frame(poisoned(t), kLocalisationSystem, px4::kAutopilotComponent, frame);
        frame[size - 1] ^= 0x5A;
        sendBytes(std::span<const std::uint8_t>(frame, size));
        break;
      }
      case InjectionKind::kWrongSystem: {
        const std::size_t size = framer.frame(poisoned(t), kForeignSystem, px4::kAutopilotComponent, frame);
        sendBytes(std::span<const std::uint8_t>(frame, size));
        break;
      }
      case InjectionKind::kStaleStamp: {
        const std::size_t size = framer.frame(poisoned(t - kStaleAge_s), kLocalisationSystem, px4::kAutopilotComponent, frame);
        sendBytes(std::span<const std::uint8_t>(frame, size));
        break;
      }
      case InjectionKind::kFlood: {
        // Checked frames that coni does not use, from a foreign autopilot: work, not harm.
        mavlink::AttitudeQuaternion attitude;
        attitude.time_boot_ms = static_cast<std::uint32_t>(t * 1e3);
        attitude.q1 = 1.0f;
        const std::size_t size = framer.frame(attitude, kForeignSystem, px4::kAutopilotComponent, frame);
        sendBytes(std::span<const std::uint8_t>(frame, size));
        break;
      }
    }
    ++injector.count;
  };

  sendOutgoing();
  const double begin = link::monotonicNow_s();
  while (!(stop && *stop)) {
    const double now = link::monotonicNow_s() - t0;
    if (now >= options.duration_s) break;
    ++stats.loop_turns;
    const double behind = now - simulation.time_s();
    if (behind >= options.behind_threshold_s) ++stats.behind_turns;
    stats.max_behind_s = std::max(stats.max_behind_s, behind);
    // What arrived, each frame at its arrival: the world first brought to it.
    for (int read = 0; read < kMaxReadsPerTurn; ++read) {
      const std::size_t size = link.receive(buffer);
      if (size == 0) break;
      ++stats.datagrams_received;
      const double arrival = std::max(link::monotonicNow_s() - t0, simulation.time_s());
      simulation.advanceTo(arrival);
      parser.feed(std::span<const std::uint8_t>(buffer.data(), size),
                  [&](const mavlink::Frame& f) { simulation.receive(f, std::max(arrival, simulation.time_s())); });
    }
    simulation.advanceTo(link::monotonicNow_s() - t0);
    sendOutgoing();
    const double t = simulation.time_s();
    for (Injector& injector : injectors)
      while (injector.next_s <= t) {
        inject(injector, t);
        injector.next_s += 1.0 / injector.spec.rate_hz;
      }
    // Sleep until the next world step is due or a datagram arrives.
    const double wait_s = std::max(0.0, t0 + simulation.time_s() + simulation.step_s() - link::monotonicNow_s());
    pollfd fd{link.fd(), POLLIN, 0};
    timespec timeout{static_cast<time_t>(wait_s), static_cast<long>((wait_s - std::floor(wait_s)) * 1e9)};
    ppoll(&fd, 1, &timeout, nullptr);  // EINTR: the loop checks *stop
  }
  stats.stopped_by_signal = stop && *stop;
  stats.wall_s = link::monotonicNow_s() - begin;
  stats.parser = parser.stats();
  for (std::size_t i = 0; i < injectors.size(); ++i)
    for (std::size_t k = 0; k < std::size(kInjectionKinds); ++k)
      if (injectors[i].spec.kind == kInjectionKinds[k]) stats.injected[k] += injectors[i].count;
  return stats;
}

}  // namespace coni::vehicle_sim
