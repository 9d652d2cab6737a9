// Pinocchio timings for the shipped URDF arms, the counterpart of
// `benches/urdf_arms.rs`: the same models (fixed base, fixed joints merged by
// Pinocchio's URDF parser; the shipped Panda has no finger joints, so nothing
// is locked, as with the Rust loader's default options), the same STATES
// deterministic states (the formula of `unit` below, evaluated in the same
// order as in Rust), the same operations:
//
//   crba                       (M, upper triangle)
//   computeCoriolisMatrix      (V)
//   computeGeneralizedGravity  (G)
//   aba                        (forward dynamics)
//   rnea                       (inverse dynamics)
//
// Usage: timing NAME URDF [NAME URDF ...]. Prints, per arm and operation,
//   check NAME OP SUM      (the sum of the outputs over the states)
//   time NAME OP NS        (median ns per call over REPS repetitions)
// Built and run by compare.py beside this file.

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace pin = pinocchio;

static const int STATES = 64;
static const int REPS = 15;
static const long CALLS = 20000;

// frac(off + k phi + i (sqrt 2 - 1)), as `unit` in benches/urdf_arms.rs.
static double unit(int k, int i, double off) {
  double x = off + k * 0.6180339887498949 + i * 0.41421356237309503;
  return x - std::floor(x);
}

struct State {
  Eigen::VectorXd q, v, a, tau;
};

template <typename F>
static double median_ns(const std::vector<State> &states, F &&call) {
  for (long c = 0; c < CALLS / 4; ++c) call(states[c % STATES]);
  std::vector<double> per_call;
  for (int r = 0; r < REPS; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    for (long c = 0; c < CALLS; ++c) call(states[(c + 1) % STATES]);
    auto t1 = std::chrono::steady_clock::now();
    per_call.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / CALLS);
  }
  std::sort(per_call.begin(), per_call.end());
  return per_call[REPS / 2];
}

int main(int argc, char **argv) {
  if (argc < 3 || argc % 2 != 1) {
    std::fprintf(stderr, "usage: %s NAME URDF [NAME URDF ...]\n", argv[0]);
    return 2;
  }
  for (int arg = 1; arg + 1 < argc; arg += 2) {
    const std::string name = argv[arg];
    pin::Model model;
    pin::urdf::buildModel(argv[arg + 1], model);
    pin::Data data(model);
    const int n = model.nv;
    if (model.nq != n) {
      std::fprintf(stderr, "%s: nq != nv (continuous joints?)\n", name.c_str());
      return 1;
    }
    std::vector<State> states(STATES);
    for (int k = 0; k < STATES; ++k) {
      State &s = states[k];
      s.q.resize(n), s.v.resize(n), s.a.resize(n), s.tau.resize(n);
      for (int i = 0; i < n; ++i) {
        const double lo = model.lowerPositionLimit[i], hi = model.upperPositionLimit[i];
        s.q[i] = lo + (hi - lo) * unit(k, i, 0.1);
        s.v[i] = -2.0 + 4.0 * unit(k, i, 0.3);
        s.a[i] = -2.0 + 4.0 * unit(k, i, 0.5);
        s.tau[i] = -20.0 + 40.0 * unit(k, i, 0.7);
      }
    }
    double sums[5] = {0, 0, 0, 0, 0};
    for (const State &s : states) {
      pin::crba(model, data, s.q);
      for (int c = 0; c < n; ++c)
        for (int r = 0; r <= c; ++r) sums[0] += data.M(r, c);
      sums[1] += pin::computeCoriolisMatrix(model, data, s.q, s.v).sum();
      sums[2] += pin::computeGeneralizedGravity(model, data, s.q).sum();
      sums[3] += pin::aba(model, data, s.q, s.v, s.tau).sum();
      sums[4] += pin::rnea(model, data, s.q, s.v, s.a).sum();
    }
    const char *ops[5] = {"crba", "coriolis", "gravity", "aba", "rnea"};
    for (int o = 0; o < 5; ++o) std::printf("check %s %s %.17e\n", name.c_str(), ops[o], sums[o]);
    double t[5];
    t[0] = median_ns(states, [&](const State &s) { pin::crba(model, data, s.q); });
    t[1] = median_ns(states, [&](const State &s) { pin::computeCoriolisMatrix(model, data, s.q, s.v); });
    t[2] = median_ns(states, [&](const State &s) { pin::computeGeneralizedGravity(model, data, s.q); });
    t[3] = median_ns(states, [&](const State &s) { pin::aba(model, data, s.q, s.v, s.tau); });
    t[4] = median_ns(states, [&](const State &s) { pin::rnea(model, data, s.q, s.v, s.a); });
    for (int o = 0; o < 5; ++o) std::printf("time %s %s %.1f\n", name.c_str(), ops[o], t[o]);
    std::fflush(stdout);
  }
  return 0;
}
