// The MAVLink codec's hot path allocates nothing: encoding, parsing and decoding frames, garbage
// and refused candidates included (mavlink/, docs/mavlink.md).
#include <gtest/gtest.h>

#include <random>

#include "coni/mavlink/codec.hpp"
#include "coni/mavlink/parser.hpp"
#include "support/counting_new.hpp"

namespace coni::mavlink {
namespace {

TEST(MavlinkAllocation, EncodeParseAndDecodeAllocateNothing) {
  ASSERT_TRUE(test::counterSeesAllocations());
  std::mt19937_64 random(5);
  Parser parser;
  std::uint8_t frame[kMaxFrameBytes];
  std::uint8_t garbage[64];
  const std::uint8_t zeros[kMaxFrameBytes + kSignatureBytes] = {};
  std::uint64_t decoded = 0;
  // A false start in the garbage may hold a frame until later bytes refute it, so frames are
  // counted in order wherever they come out.
  const auto on_frame = [&](const Frame& f) {
    Odometry back;
    decoded += decode(f, back) && back.x_m == static_cast<float>(decoded);
  };
  const long before = test::allocationCount();
  for (int i = 0; i < 2000; ++i) {
    Odometry odometry;
    odometry.time_usec = random();
    odometry.x_m = static_cast<float>(i);
    const std::size_t n = encode(odometry, {.sequence = static_cast<std::uint8_t>(i)}, frame);
    for (std::uint8_t& byte : garbage) byte = static_cast<std::uint8_t>(random());
    parser.feed(std::span(garbage, sizeof garbage), on_frame);
    parser.feed(std::span(frame, n), on_frame);
  }
  parser.feed(zeros, on_frame);  // refutes any candidate still open
  EXPECT_EQ(test::allocationCount() - before, 0);
  EXPECT_EQ(decoded, 2000u);  // the loop did the work it claims
}

}  // namespace
}  // namespace coni::mavlink
