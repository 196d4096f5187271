#pragma once
// VehicleSimulation on a real link in wall-clock time (docs/vehicle-sim.md): the world kept on
// CLOCK_MONOTONIC in the simulator's own steps, received frames handed in at their arrival,
// each outgoing message one datagram framed with its sender's own sequence counter, and the
// test hooks' injections (garbage, broken checksums, foreign systems, stale stamps, a flood).
#include <csignal>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "coni/link/link.hpp"
#include "coni/mavlink/parser.hpp"
#include "coni/vehicle_sim/vehicle_simulation.hpp"

namespace coni::vehicle_sim {

enum class InjectionKind { kGarbage, kBadChecksum, kWrongSystem, kStaleStamp, kFlood };
inline constexpr InjectionKind kInjectionKinds[] = {InjectionKind::kGarbage, InjectionKind::kBadChecksum, InjectionKind::kWrongSystem,
                                                    InjectionKind::kStaleStamp, InjectionKind::kFlood};
const char* injectionKindName(InjectionKind kind);  // "garbage", "bad-checksum", "wrong-system", "stale-stamp", "flood"

struct Injection {
  InjectionKind kind = InjectionKind::kGarbage;
  double rate_hz = 1.0;  // in (0, 100000]
};
// "KIND:RATE"; throws InputError naming `option`, the text and the known kinds.
Injection parseInjection(std::string_view text, const std::string& option = "--inject");

// The system id the injections' foreign frames come from (neither coni's three nor coni).
inline constexpr std::uint8_t kForeignSystem = 42;
// A stale stamp is this far in the past.
inline constexpr double kStaleAge_s = 2.0;

struct RunOptions {
  double duration_s = 60.0;        // wall-clock seconds, in (0, 3600]
  std::vector<Injection> injections;
  std::uint64_t seed = 1;          // the injections' draws
  // Behind: the world this far or more behind the clock when a loop turn starts.
  double behind_threshold_s = 0.005;
};

struct RunStats {
  double start_monotonic_s = 0.0;  // CLOCK_MONOTONIC at simulation time 0
  double unix_at_start_s = 0.0;
  double wall_s = 0.0;             // how long it ran
  bool stopped_by_signal = false;
  std::uint64_t loop_turns = 0;
  std::uint64_t behind_turns = 0;  // turns that began behind_threshold_s or more behind
  double max_behind_s = 0.0;
  std::uint64_t datagrams_sent = 0, send_failures = 0, datagrams_received = 0;
  mavlink::ParserStats parser;
  std::vector<std::uint64_t> injected;  // per kInjectionKinds, in order
};

// Runs `simulation` on the link until duration_s has passed or *stop is set (a signal
// handler's flag). The simulation's time 0 is the call's start; its options' unix_at_start_s is
// set here, from CLOCK_REALTIME.
RunStats run(VehicleSimulation& simulation, link::Link& link, const RunOptions& options, const volatile std::sig_atomic_t* stop);

// CLOCK_REALTIME in seconds.
double unixNow_s();

}  // namespace coni::vehicle_sim
