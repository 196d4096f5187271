#include "coni/trajectories/yaw_profile.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "coni/minco/extrema.hpp"

namespace coni::trajectories {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kUse = 0.9;  // the share of the allowance a heading may use before it is blended

double wrap(double angle) { return std::remainder(angle, kTwoPi); }

// The quintic from (y0, r0, q0) at 0 to (y1, r1, q1) at h (yaw, rate, acceleration).
struct Quintic {
  double c[6];
  double h;
  double yaw(double t) const { return ((((c[5] * t + c[4]) * t + c[3]) * t + c[2]) * t + c[1]) * t + c[0]; }
  double rate(double t) const { return (((5 * c[5] * t + 4 * c[4]) * t + 3 * c[3]) * t + 2 * c[2]) * t + c[1]; }
  double maxRate() const {
    Eigen::VectorXd r(5), minus(5);
    for (int k = 0; k < 5; ++k) r(k) = (k + 1) * c[k + 1], minus(k) = -r(k);
    return std::max(minco::polynomialMaximum(r, h).value, minco::polynomialMaximum(minus, h).value);
  }
};

Quintic quintic(double h, double y0, double r0, double q0, double y1, double r1, double q1) {
  const double i1 = 1.0 / h, i2 = i1 * i1, i3 = i2 * i1, i4 = i3 * i1, i5 = i4 * i1, d = y1 - y0;
  Quintic q{{y0, r0, 0.5 * q0, 10.0 * d * i3 - (6.0 * r0 + 4.0 * r1) * i2 - (1.5 * q0 - 0.5 * q1) * i1,
             -15.0 * d * i4 + (8.0 * r0 + 7.0 * r1) * i3 + (1.5 * q0 - q1) * i2,
             6.0 * d * i5 - 3.0 * (r0 + r1) * i4 + 0.5 * (q1 - q0) * i3},
            h};
  return q;
}

}  // namespace

YawProfile planYawProfile(const YawProfileInput& input) {
  const int N = static_cast<int>(input.times_s.size());
  YawProfile out;
  out.yaw_rad.assign(N, input.initial_yaw_rad);
  out.rate_radps.assign(N, 0.0);
  if (N == 0) return out;
  const auto& demand = input.demand;

  // Which samples the heading may be followed at.
  std::vector<char> bad(N, 0);
  for (int k = 0; k < N; ++k)
    bad[k] = !demand[k].defined || !(std::abs(demand[k].rate_radps) <= kUse * input.allowance_radps[k]);
  // Between two followable samples the heading must turn as its rates say (Hermite rule),
  // else something fast happened in between (a pass close to the faced point).
  const int pairs = input.periodic ? N : N - 1;
  for (int k = 0; k < pairs; ++k) {
    const int next = (k + 1) % N;
    if (bad[k] || bad[next]) continue;
    const double h = next > k ? input.times_s[next] - input.times_s[k] : input.times_s[0] + input.period_s - input.times_s[k];
    const flatness::YawDemand& a = demand[k];
    const flatness::YawDemand& b = demand[next];
    const double predicted = 0.5 * h * (a.rate_radps + b.rate_radps) + h * h / 12.0 * (a.accel_radps2 - b.accel_radps2);
    if (std::abs(wrap(b.yaw_rad - a.yaw_rad) - predicted) > 1e-3 + 1e-2 * std::abs(predicted)) bad[k] = bad[next] = 1;
  }
  int first_good = -1;
  for (int k = 0; k < N && first_good < 0; ++k)
    if (!bad[k]) first_good = k;
  if (first_good < 0) return out;  // never defined: the initial yaw, held

  // The working sequence: the samples in order; a lap starts at the middle of its longest
  // followable run and ends at that sample again, one period later.
  int start = 0;
  if (input.periodic) {
    int best_length = -1;
    for (int k = 0; k < N; ++k) {
      if (bad[k] || !bad[(k + N - 1) % N]) continue;  // runs start after a bad sample
      int length = 0;
      while (length < N && !bad[(k + length) % N]) ++length;
      if (length > best_length) best_length = length, start = (k + length / 2) % N;
    }
    if (best_length < 0) start = 0;  // every sample followable
  }
  const int L = input.periodic ? N + 1 : N;
  auto sample = [&](int k) { return (start + k) % N; };
  auto time = [&](int k) {
    const int s = sample(k);
    return input.times_s[s] + (input.periodic && start + k >= N ? input.period_s : 0.0);
  };
  std::vector<double> yaw(L), rate(L);
  auto isBad = [&](int k) { return bad[sample(k)] != 0; };

  // The unwrapped heading at good samples, left to right, blending across bad runs.
  int k = 0;
  int floor_index = 0;  // blends do not reach left of here (the end of the previous one)
  if (isBad(0)) {
    floor_index = -1;
  } else {
    const double d = demand[sample(0)].yaw_rad;
    yaw[0] = input.periodic ? d : d + kTwoPi * std::round((input.initial_yaw_rad - d) / kTwoPi);
    rate[0] = demand[sample(0)].rate_radps;
  }
  while (k < L - 1 || (k == 0 && isBad(0))) {
    int next = k + 1;
    if (!(floor_index < 0 && k == 0) && !isBad(next)) {
      const flatness::YawDemand& d = demand[sample(next)];
      yaw[next] = yaw[k] + wrap(d.yaw_rad - demand[sample(k)].yaw_rad);
      rate[next] = d.rate_radps;
      k = next;
      continue;
    }
    // A bad run: [b0, b1]; blend from a (a good sample, or -1: a free start) to b (or L: a free end).
    const int b0 = (floor_index < 0 && k == 0) ? 0 : next;
    int b1 = b0;
    while (b1 + 1 < L && isBad(b1 + 1)) ++b1;
    int a = b0 - 1, b = b1 + 1;
    const int lowest = floor_index < 0 ? -1 : floor_index;
    const int highest = input.periodic ? L - 1 : L;
    int widen = 0;
    Quintic best{};
    double best_excess = INFINITY;
    int best_a = a, best_b = b;
    while (true) {
      const int aa = std::max(a - widen, lowest);
      int bb = std::min(b + widen, highest);
      while (bb < highest && isBad(bb)) ++bb;  // never end on a bad sample: merge the next run
      const double ta = aa < 0 ? time(0) : time(aa), tb = bb >= L ? time(L - 1) : time(bb);
      // End states: the heading (on the branch the turn between them implies), or free.
      double ya = 0, ra = 0, qa = 0, yb = 0, rb = 0, qb = 0;
      if (aa >= 0) ya = yaw[aa], ra = demand[sample(aa)].rate_radps, qa = demand[sample(aa)].accel_radps2;
      if (bb < L) {
        const flatness::YawDemand& d = demand[sample(bb)];
        rb = d.rate_radps, qb = d.accel_radps2;
        double target = input.initial_yaw_rad;
        if (aa >= 0) {  // the turn the heading makes in between, from its defined samples
          target = ya;
          int last = aa;
          for (int i = aa + 1; i <= bb; ++i) {
            if (!demand[sample(i)].defined) continue;
            target += wrap(demand[sample(i)].yaw_rad - demand[sample(last)].yaw_rad);
            last = i;
          }
        }
        yb = d.yaw_rad + kTwoPi * std::round((target - d.yaw_rad) / kTwoPi);
      }
      const double h = tb - ta;
      if (aa < 0 && bb >= L) {  // never defined within reach: hold
        ya = yb = input.initial_yaw_rad;
      } else if (aa < 0) {
        ya = yb - 0.5 * h * rb;  // from rest in yaw, turning up to the heading's rate
      } else if (bb >= L) {
        yb = ya + 0.5 * h * ra;  // coming to rest in yaw
      }
      const Quintic q = h > 0.0 ? quintic(h, ya, aa < 0 ? 0.0 : ra, aa < 0 ? 0.0 : qa, yb, bb >= L ? 0.0 : rb, bb >= L ? 0.0 : qb)
                                : Quintic{{ya, 0, 0, 0, 0, 0}, 0.0};
      double allowance = INFINITY;
      for (int i = std::max(aa, 0); i <= std::min(bb, L - 1); ++i) allowance = std::min(allowance, input.allowance_radps[sample(i)]);
      const double excess = (h > 0.0 ? q.maxRate() : 0.0) - kUse * allowance;
      if (excess < best_excess) best = q, best_excess = excess, best_a = aa, best_b = bb;
      if (excess <= 0.0 || (aa == lowest && bb == highest)) break;
      widen = widen == 0 ? 1 : 2 * widen;
    }
    ++out.blends;
    const double ta = best_a < 0 ? time(0) : time(best_a);
    for (int i = std::max(best_a, 0); i <= std::min(best_b, L - 1); ++i) {
      const double t = time(i) - ta;
      yaw[i] = best.h > 0.0 ? best.yaw(t) : best.c[0];
      rate[i] = best.h > 0.0 ? best.rate(t) : 0.0;
    }
    if (best_b >= L) break;
    // The blend ends on the heading's branch: continue unwrapping from there.
    yaw[best_b] = best.h > 0.0 ? best.yaw(best.h) : best.c[0];
    rate[best_b] = demand[sample(best_b)].rate_radps;
    floor_index = best_b;
    k = best_b;
  }
  for (int i = 0; i < N; ++i) out.yaw_rad[sample(i)] = yaw[i], out.rate_radps[sample(i)] = rate[i];
  return out;
}

}  // namespace coni::trajectories
