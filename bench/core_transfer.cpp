// core_transfer: what moving data between two cores costs on this machine, the limit of
// the producer's 2-thread speed-up (producer/README_producer.md, "Performance").
//   1. ping-pong: two threads hand one atomic back and forth; the round trip is two
//      cache-line transfers between the cores.
//   2. the step's memory pattern on N = 6000 particles without the physics: each thread
//      drifts its half of shared structure-of-arrays state (and packed copies), reads 6
//      partners per particle from the packed copies, and kicks its half; a fraction
//      `cross` of the partners lie in the other thread's half (0.16 is the fraction of
//      pairs crossing between two spatial halves of the N = 6000 box at delta = 0.41).
//   3. as 2, but the crossing partners come from a boundary layer (1/8 of each half, as
//      in a spatial split), read either directly or from ghost copies that the owner
//      writes once per step as one contiguous block (a halo exchange), with plain or
//      with non-temporal stores (which skip the read-for-ownership of lines the other
//      core holds).
//   4. an OpenMP barrier between the two threads, and a block of 24 or 64 KB handed from
//      one core to the other and back (written by one, read by the other, alternately;
//      plain or non-temporal stores): what a halo exchange costs at best per step.
// Prints the round trip, the barrier and the block hand-offs, then seconds of each step
// pattern on 1 and 2 threads (twice each: a machine's speed can drift).
// Usage: core_transfer [steps=10000]
#include <omp.h>

#if defined(__AVX__)
#include <immintrin.h>
#endif

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <random>
#include <thread>
#include <vector>

namespace {

struct alignas(32) P4 {
  double v[4];
};

/// Waits until `flag` holds `value` (the other thread's release).
inline void spin_until(const std::atomic<int>& flag, int value) {
  while (flag.load(std::memory_order_acquire) != value) {
  }
}

double ping_pong_ns(int rounds) {
  alignas(64) static std::atomic<int> flag{0};
  flag.store(0);
  const auto t0 = std::chrono::steady_clock::now();
  std::thread other([&] {
    for (int i = 0; i < rounds; ++i) {
      spin_until(flag, 2 * i + 1);
      flag.store(2 * i + 2, std::memory_order_release);
    }
  });
  for (int i = 0; i < rounds; ++i) {
    flag.store(2 * i + 1, std::memory_order_release);
    spin_until(flag, 2 * i + 2);
  }
  other.join();
  return std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / rounds;
}

/// Copies a 32-byte record, with a non-temporal store when `nt` (and AVX is there).
inline void copy_record(P4& dst, const P4& src, bool nt) {
#if defined(__AVX__)
  if (nt) {
    _mm256_stream_pd(dst.v, _mm256_load_pd(src.v));
    return;
  }
#endif
  dst = src;
}
inline void store_fence() {
#if defined(__AVX__)
  _mm_sfence();
#endif
}

/// threads: 1 or 2; cross: fraction of partners in the other half; layer: the crossing
/// partners are drawn from the first 1/8 of the other half instead of all of it; ghost:
/// read them from per-step ghost copies (needs layer); nt: write those copies with
/// non-temporal stores.
double step_pattern(int threads, double cross, bool layer, bool ghost, int steps, bool nt = false) {
  const std::size_t n = 6000, per = 6;
  std::vector<double> x(n, 1.0), y(n, 1.0), z(n, 1.0), vx(n, 0.0), vy(n, 0.0), vz(n, 0.0), fx(n, 0.0), fy(n, 0.0),
      fz(n, 0.0), rad(n, 0.5);
  std::vector<P4> P(n), W(n), F(n);
  std::mt19937 g(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<unsigned> nb(n * per);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < per; ++k) {
      std::size_t half = i < n / 2 ? 0 : 1;
      const bool crossing = u(g) < cross;
      if (crossing) half = 1 - half;
      nb[i * per + k] = static_cast<unsigned>(half * (n / 2) + g() % (crossing && layer ? n / 8 : n / 2));
    }
  // Ghosts: export[t] = the particles of half t that the other half reads, in index order;
  // a crossing partner j becomes n + its slot in the exporter's list.
  std::vector<std::vector<unsigned>> exports(2);
  std::vector<unsigned> local = nb;
  if (ghost) {
    std::vector<unsigned> slot(n, 0);
    for (std::size_t t = 0; t < 2; ++t) {
      std::vector<char> needed(n, 0);
      for (std::size_t i = t * n / 2; i < (t + 1) * n / 2; ++i)
        for (std::size_t k = 0; k < per; ++k)
          if ((nb[i * per + k] < n / 2 ? 0u : 1u) != t) needed[nb[i * per + k]] = 1;
      for (std::size_t j = 0; j < n; ++j)
        if (needed[j]) slot[j] = static_cast<unsigned>(exports[1 - t].size()), exports[1 - t].push_back(static_cast<unsigned>(j));
    }
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t k = 0; k < per; ++k) {
        const unsigned j = nb[i * per + k];
        if ((i < n / 2) != (j < n / 2)) local[i * per + k] = static_cast<unsigned>(n) + slot[j];
      }
  }
  std::vector<P4> ghost_p[2], ghost_w[2];
  for (std::size_t t = 0; t < 2; ++t) ghost_p[t].resize(exports[t].size()), ghost_w[t].resize(exports[t].size());
  const auto t0 = std::chrono::steady_clock::now();
  for (int s = 0; s < steps; ++s) {
#pragma omp parallel num_threads(threads)
    {
      const std::size_t id = static_cast<std::size_t>(omp_get_thread_num());
      const std::size_t b = threads == 1 ? 0 : id * n / 2, e = threads == 1 ? n : (id + 1) * n / 2;
#pragma omp simd
      for (std::size_t i = b; i < e; ++i) {
        const double wx = vx[i] + 1e-3 * fx[i], wy = vy[i] + 1e-3 * fy[i], wz = vz[i] + 1e-3 * fz[i];
        vx[i] = wx, vy[i] = wy, vz[i] = wz;
        W[i] = P4{{wx, wy, wz, 0.0}};
        x[i] += 1e-6 * wx, y[i] += 1e-6 * wy, z[i] += 1e-6 * wz;
        P[i] = P4{{x[i], y[i], z[i], rad[i]}};
      }
      if (ghost && threads == 2)
      {
        for (std::size_t q = 0; q < exports[id].size(); ++q)
          copy_record(ghost_p[id][q], P[exports[id][q]], nt), copy_record(ghost_w[id][q], W[exports[id][q]], nt);
        if (nt) store_fence();
      }
#pragma omp barrier
      const bool via_ghost = ghost && threads == 2;
      const P4* gp = via_ghost ? ghost_p[1 - id].data() : nullptr;
      const P4* gw = via_ghost ? ghost_w[1 - id].data() : nullptr;
      const unsigned* list = via_ghost ? local.data() : nb.data();
      for (std::size_t i = b; i < e; ++i) {
        double s0 = 0.0, s1 = 0.0, s2 = 0.0;
        for (std::size_t k = 0; k < per; ++k) {
          const unsigned j = list[i * per + k];
          const P4& pj = j < n ? P[j] : gp[j - n];
          const P4& wj = j < n ? W[j] : gw[j - n];
          s0 += pj.v[0] - P[i].v[0] + wj.v[0];
          s1 += pj.v[1] - P[i].v[1];
          s2 += pj.v[2] * 1e-9;
        }
        F[i] = P4{{s0 * 1e-9, s1 * 1e-9, s2, 0.0}};
      }
#pragma omp barrier
#pragma omp simd
      for (std::size_t i = b; i < e; ++i) {
        fx[i] = F[i].v[0] - 0.01 * W[i].v[0], fy[i] = F[i].v[1], fz[i] = F[i].v[2];
        vx[i] += 1e-3 * fx[i], vy[i] += 1e-3 * fy[i], vz[i] += 1e-3 * fz[i];
      }
    }
  }
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double check = 0.0;
  for (std::size_t i = 0; i < n; ++i) check += x[i];
  if (check != check) std::fprintf(stderr, "core_transfer: NaN\n");
  return sec;
}

/// Microseconds per OpenMP barrier between two threads.
double barrier_us(int rounds) {
  const auto t0 = std::chrono::steady_clock::now();
#pragma omp parallel num_threads(2)
  for (int r = 0; r < rounds; ++r) {
#pragma omp barrier
  }
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() / rounds;
}

/// Microseconds per round of a block of `bytes` written by one thread and then read by
/// the other (a flag hands it over and back): one direction of a halo exchange.
double handoff_us(std::size_t bytes, bool nt, int rounds) {
  const std::size_t nrec = bytes / sizeof(P4);
  std::vector<P4> block(nrec), src(nrec);
  for (std::size_t k = 0; k < nrec; ++k) src[k] = P4{{1.0 * k, 2.0, 3.0, 4.0}};
  alignas(64) static std::atomic<int> flag{0};
  flag.store(0);
  double sink = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  std::thread reader([&] {
    double s = 0.0;
    for (int r = 0; r < rounds; ++r) {
      spin_until(flag, 2 * r + 1);
      for (std::size_t k = 0; k < nrec; ++k) s += block[k].v[0] + block[k].v[3];
      flag.store(2 * r + 2, std::memory_order_release);
    }
    sink = s;
  });
  for (int r = 0; r < rounds; ++r) {
    for (std::size_t k = 0; k < nrec; ++k) copy_record(block[k], src[k], nt);
    if (nt) store_fence();
    flag.store(2 * r + 1, std::memory_order_release);
    spin_until(flag, 2 * r + 2);
  }
  reader.join();
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() / rounds;
  if (sink != sink) std::fprintf(stderr, "core_transfer: NaN\n");
  return us;
}

}  // namespace

int main(int argc, char** argv) {
  const int steps = argc > 1 ? std::atoi(argv[1]) : 10000;
  if (steps < 1) {
    std::fprintf(stderr, "core_transfer: steps must be >= 1, got '%s'\n", argv[1]);
    return 2;
  }
  std::printf("ping-pong round trip between two threads: %.0f ns\n", ping_pong_ns(200000));
  std::printf("OpenMP barrier of two threads: %.2f us\n", barrier_us(100000));
  for (const std::size_t kb : {24u, 64u})
    for (const bool nt : {false, true})
      std::printf("a %zu KB block written by one core, then read by the other, %s stores: %.2f us per round\n", kb,
                  nt ? "non-temporal" : "plain", handoff_us(kb * 1024, nt, 20000));
  struct Case {
    double cross;
    bool layer, ghost;
    const char* what;
  };
  for (const Case& c : {Case{0.0, false, false, "no partner in the other half"},
                        Case{0.16, false, false, "16 % anywhere in the other half"},
                        Case{0.16, true, false, "16 % in a boundary layer of the other half"},
                        Case{0.16, true, true, "16 % in a boundary layer, read from ghost copies"}})
    for (int rep = 0; rep < 2; ++rep) {
      const double one = step_pattern(1, c.cross, c.layer, false, steps);
      const double two = step_pattern(2, c.cross, c.layer, c.ghost, steps);
      if (c.ghost)
        std::printf("step pattern, N = 6000, %d steps, %s: 1 thread %.3f s, 2 threads %.3f s (%.3f s with "
                    "non-temporal stores of the copies)\n",
                    steps, c.what, one, two, step_pattern(2, c.cross, c.layer, true, steps, true));
      else
        std::printf("step pattern, N = 6000, %d steps, %s: 1 thread %.3f s, 2 threads %.3f s\n", steps, c.what, one, two);
    }
  return 0;
}
