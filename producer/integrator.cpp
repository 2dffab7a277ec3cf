// integrator: the velocity-Verlet step with affine box motion (see integrator.hpp).
#include "producer/integrator.hpp"

#include "formats/test_point.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <utility>

#include <fmt/core.h>
#include <omp.h>
#if defined(__AVX__)
#include <immintrin.h>
#endif

#include "producer/periodic.hpp"
#include "producer/thread_domains.hpp"

namespace jamlines::producer {

Dynamics::Dynamics(Particles particles, const Box& box, const DynamicsParams& params)
    : p_(std::move(particles)),
      prm_(params),
      ref_edges_(box.edges()),
      box_(box),
      list_(params.skin, params.threads),
      drift_max_(2 * static_cast<std::size_t>(std::max(1, params.threads))),
      force_done_(static_cast<std::size_t>(std::max(1, params.threads))),
      balancer_(static_cast<std::size_t>(std::max(1, params.threads))) {
  if (params.near_shell != 0.0) {
    if (!(params.near_shell > 0.0 && params.near_shell < params.skin))
      throw std::invalid_argument(fmt::format("the near-list shell {} must be in (0, skin = {}) (units of 2 r_L)",
                                              params.near_shell, params.skin));
    near_.emplace(params.near_shell);
  }
  const std::size_t n = p_.size();
  for (std::size_t i = 0; i < n; ++i) {
    p_.x[i] = wrap_once(p_.x[i], box_.edge(0));
    p_.y[i] = wrap_once(p_.y[i], box_.edge(1));
    p_.z[i] = wrap_once(p_.z[i], box_.edge(2));
    r_max_ = std::max(r_max_, p_.radius[i]);
  }
  if (list_.domains() > 1) {  // slabs, one per thread (integrator.hpp)
    order_ = slab_order(p_, box_, list_.domains());
    p_ = p_.permuted(order_);
    inverse_.resize(n);
    for (std::size_t k = 0; k < n; ++k) inverse_[order_[k]] = static_cast<std::uint32_t>(k);
  }
  pack_positions();
  vel4_.resize(n);
  for (std::size_t i = 0; i < n; ++i) vel4_[i] = Packed4{{p_.vx[i], p_.vy[i], p_.vz[i], 0.0}};  // v~ = v
  build_list();
  compute_contact_forces();
  for (std::size_t i = 0; i < n; ++i) {
    double fx, fy, fz;
    sum_forces(i, fx, fy, fz);
    p_.fx[i] = fx - prm_.gamma_b * vel4_[i].v[0];
    p_.fy[i] = fy - prm_.gamma_b * vel4_[i].v[1];
    p_.fz[i] = fz - prm_.gamma_b * vel4_[i].v[2];
  }
}

void Dynamics::build_list() {
  // The domains' shares from the threads' busy time since the last build (the split
  // changes no result: domain_balance.hpp).
  if (list_.domains() > 1 && !next_shares_.empty()) {
    list_.set_shares(std::move(next_shares_));
    next_shares_.clear();
  } else if (list_.domains() > 1 && prm_.balance_domains) {
    list_.set_shares(balancer_.next_shares(list_.shares()));
  }
  test_point("list:build");  // a kill test's pause (formats/test_point.hpp); no-op otherwise
  list_.build(p_, box_);
  test_point("list:built");
  near_stale_ = true;  // a near list is a subset of the list it was filtered from
  // The domains' ranges may have moved: a domain's force buffer is zero outside its own
  // range only up to the particles it owned (the kick zeroes those), so the next force
  // evaluation zeroes the new ranges first.
  forces_zeroed_ = false;
  // Room for the ghost slots after the n particles, and their state; the owners copy
  // their particles into the new slots in the next force evaluation.
  const std::size_t records = p_.size() + list_.ghosts();
  pos4_.resize(records);
  vel4_.resize(records);
  ghost_vel_.resize(list_.ghosts());
  // Each domain's block of ghost forces starts on a cache line (write_ghost_forces), in
  // one buffer with a line of slack for the alignment.
  gf_base_.assign(list_.domains(), 0);
  std::size_t gf_size = 0;
  for (std::size_t d = 0; list_.domains() > 1 && d < list_.domains(); ++d) {  // (one domain: no exports)
    gf_base_[d] = gf_size;
    gf_size += (3 * list_.exports(d).size() + 7) / 8 * 8;
  }
  ghost_force_.assign(gf_size + 8, 0.0);
  ghosts_stale_ = true;
  for (ForceDone& f : force_done_) f.step.store(-1);
}

void Dynamics::pack_positions() {
  const std::size_t n = p_.size();
  pos4_.resize(n);
  for (std::size_t i = 0; i < n; ++i) pos4_[i] = Packed4{{p_.x[i], p_.y[i], p_.z[i], p_.radius[i]}};
}

void Dynamics::repartition() {
  const std::vector<std::uint32_t> from = slab_order(p_, box_, list_.domains());
  p_ = p_.permuted(from);
  std::vector<std::uint32_t> order(from.size());
  for (std::size_t k = 0; k < from.size(); ++k) order[k] = order_[from[k]];
  order_ = std::move(order);
  for (std::size_t k = 0; k < order_.size(); ++k) inverse_[order_[k]] = static_cast<std::uint32_t>(k);
  pack_positions();  // the drift reads the records (kick_drift)
  build_list();
}

const Particles& Dynamics::particles() const {
  if (order_.empty()) return p_;
  if (!own_order_valid_) {
    own_order_ = p_.permuted(inverse_);
    own_order_valid_ = true;
  }
  return own_order_;
}

void Dynamics::restore(const Particles& state, double scale, double rate, const std::vector<std::uint32_t>& order,
                       std::int64_t steps) {
  const std::size_t n = state.size();
  if (list_.domains() > 1 && !order.empty()) {
    // A permutation that keeps the large particles first, or the checkpoint is not ours
    // (checked before anything is replaced).
    std::vector<char> seen(n, 0);
    bool ok = order.size() == n;
    for (std::size_t k = 0; ok && k < n; ++k) {
      const std::uint32_t i = order[k];
      ok = i < n && seen[i] == 0 && (k < state.n_large) == (i < state.n_large);
      if (ok) seen[i] = 1;
    }
    if (!ok)
      throw std::invalid_argument(fmt::format("the particle order to restore is not a permutation of the {} particles "
                                              "that keeps the {} large ones first",
                                              n, state.n_large));
  }
  own_order_valid_ = false;
  steps_ = steps;
  scale_ = scale;
  rate_ = rate;
  box_ = Box({ref_edges_[0] * scale, ref_edges_[1] * scale, ref_edges_[2] * scale});
  if (list_.domains() == 1) {
    p_ = state;
  } else if (order.empty()) {
    order_ = slab_order(state, box_, list_.domains());
    p_ = state.permuted(order_);
  } else {
    order_ = order;
    p_ = state.permuted(order_);
  }
  if (!order_.empty()) {
    inverse_.resize(n);
    for (std::size_t k = 0; k < n; ++k) inverse_[order_[k]] = static_cast<std::uint32_t>(k);
  }
  pack_positions();
  vel4_.resize(p_.size());
  build_list();
}

PairForceInput Dynamics::force_input() const {
  PairForceInput in;
  in.position = pos4_.data();
  in.velocity = vel4_.data();
  in.n = p_.size();
  in.r_max = r_max_;
  in.box = box_;
  in.strain_rate = rate_;
  in.touch_margin = margin_;
  return in;
}

void Dynamics::compute_contact_forces(bool observe) {
  forces_zeroed_ = false;  // force_ holds these forces
  const std::size_t n = p_.size();
  for (std::size_t d = 0; d < list_.domains(); ++d) {
    copy_ghosts(list_, d, n, pos4_.data());
    copy_ghosts(list_, d, n, vel4_.data());
  }
  contact_forces(force_input(), list_, prm_.contact, force_, observe ? &sums_ : nullptr);
}

inline void Dynamics::sum_forces(std::size_t i, double& fx, double& fy, double& fz) const {
  // Domain buffers in domain order; each particle's force is in its own domain's buffer
  // (the others hold zero there).
  fx = force_[0][i].v[0], fy = force_[0][i].v[1], fz = force_[0][i].v[2];
  for (std::size_t c = 1; c < force_.size(); ++c) fx += force_[c][i].v[0], fy += force_[c][i].v[1], fz += force_[c][i].v[2];
}

namespace {

/// Whether OMP_WAIT_POLICY asks waiting threads to sleep (passive) rather than spin.
bool passive_waits() {
  static const bool passive = [] {
    const char* w = std::getenv("OMP_WAIT_POLICY");
    return w != nullptr && (std::strcmp(w, "passive") == 0 || std::strcmp(w, "PASSIVE") == 0);
  }();
  return passive;
}

/// Waits until `step` has reached `target`, written by the other thread of the region
/// (which is about to): spinning, as the OpenMP barriers do by default; with
/// OMP_WAIT_POLICY=passive, as there, after a short spin it sleeps until the writer's
/// notify (publish_step). Yielding the core instead made 2-thread runs on a machine with
/// both cores taken by other work 1.3-4x slower still (the waiting thread lost its core for
/// a scheduler tick at a time).
inline void wait_for_step(std::atomic<std::int64_t>& step, std::int64_t target) {
  for (int spins = 0;; ++spins) {
    const std::int64_t seen = step.load(std::memory_order_acquire);
    if (seen >= target) return;
    if (spins > 2000 && passive_waits()) {
      step.wait(seen, std::memory_order_acquire);
    } else {
#if defined(__x86_64__) || defined(__i386__)
      __builtin_ia32_pause();
#endif
    }
  }
}

/// Sets `step` for wait_for_step (and wakes a sleeping waiter under a passive wait policy).
inline void publish_step(std::atomic<std::int64_t>& step, std::int64_t value) {
  step.store(value, std::memory_order_release);
  if (passive_waits()) step.notify_all();
}

/// The arrays of the kick and drift loop (Dynamics::advance), and its constants.
struct DriftArrays {
  double *vx, *vy, *vz, *fx, *fy, *fz;
  const double* im;
  Packed4 *P, *W;
  const double *x0, *y0, *z0;  // the Verlet list's reference positions
  const double *x1, *y1, *z1;  // the near list's
};
struct DriftConstants {
  double hdt, s, dts2, lx, ly, lz, sx0, sy0, sz0, sx1, sy1, sz1;
  MinimumImage mi;
};
/// The kick's own inputs: a domain's contact forces (zeroed as they are read) and gamma_b.
struct KickInput {
  Packed4* F = nullptr;
  double gamma_b = 0.0;
};

/// Particles [begin, end) through the end of one step and (Drift) the start of the next
/// (Dynamics::step, integrator.hpp). With Kick, the last kick of a step: the total force
/// F_contact - gamma_b v~ from the domain's contact forces F (which it zeroes for the next
/// step's sums: the line is at hand), and v(t+dt) = v' + dt/2 a(t+dt); the force goes
/// into (fx, fy, fz) without Drift, and with it only into the drift: the state between
/// two steps of one region needs no stored force (the next kick writes it; the region's
/// last step has no Drift), and not writing it saved 2-4 % of a 1-thread step.
/// With Drift, the first kick and the drift of a step: v' = v(t) + dt/2 a(t) into (vx, vy,
/// vz), v~ into the records W, the new position into the records P only (the caller
/// copies them to the state at the region's end, sync_positions), with the maxima of one
/// step's drift (d2), of the predicted velocity (p2) and of the displacement since the
/// Verlet list's build (u2) or, with Near, since the near list's (n2; the caller bounds u2
/// from it, NearList::verlet_offset()). Kick and Drift together are one step's end and
/// the next one's start in one pass over the particles: the same operations as the two
/// passes, so the same bits (-ffp-contract=off), with one read of the arrays instead of
/// two (the step's arrays, ~1.6 MB at N = 6000 by their sizes, exceed a typical core's L2;
/// bench/step_from_checkpoint times the step). A function of
/// its own with its arrays as restrict locals: as a lambda (captures by reference) GCC
/// vectorised the drift with gathers, 3x slower.
template <bool Kick, bool Drift, bool Near>
void kick_drift(const DriftArrays& arr, const DriftConstants& c, const KickInput& kin, std::size_t begin,
                std::size_t end, double& max_u2, double& max_d2, double& max_p2, double& max_n2, double& probe) {
  double* __restrict vx = arr.vx;
  double* __restrict vy = arr.vy;
  double* __restrict vz = arr.vz;
  double* __restrict fx = arr.fx;
  double* __restrict fy = arr.fy;
  double* __restrict fz = arr.fz;
  const double* __restrict im = arr.im;
  Packed4* __restrict P = arr.P;
  Packed4* __restrict W = arr.W;
  Packed4* __restrict F = kin.F;
  const double* __restrict x0 = arr.x0;
  const double* __restrict y0 = arr.y0;
  const double* __restrict z0 = arr.z0;
  const double* __restrict x1 = arr.x1;
  const double* __restrict y1 = arr.y1;
  const double* __restrict z1 = arr.z1;
  const double hdt = c.hdt, s = c.s, dts2 = c.dts2, lx = c.lx, ly = c.ly, lz = c.lz, gb = kin.gamma_b;
  const double sx0 = c.sx0, sy0 = c.sy0, sz0 = c.sz0, sx1 = c.sx1, sy1 = c.sy1, sz1 = c.sz1;
  const MinimumImage mi = c.mi;
  double mu2 = max_u2, md2 = max_d2, mp2 = max_p2, mn2 = max_n2, pr = probe;
#pragma omp simd reduction(max : mu2, md2, mp2, mn2) reduction(+ : pr)
  for (std::size_t i = begin; i < end; ++i) {
    const double h = hdt * im[i];
    double tx, ty, tz, ux, uy, uz;
    if constexpr (Kick) {
      tx = F[i].v[0] - gb * W[i].v[0], ty = F[i].v[1] - gb * W[i].v[1], tz = F[i].v[2] - gb * W[i].v[2];
      if constexpr (!Drift) fx[i] = tx, fy[i] = ty, fz[i] = tz;  // (with Drift the next kick writes them)
      // Zeroed for the next step's sums, one element at a time (an aggregate store kept
      // GCC from vectorising the loop).
      F[i].v[0] = 0.0, F[i].v[1] = 0.0, F[i].v[2] = 0.0, F[i].v[3] = 0.0;
      ux = vx[i] + h * tx, uy = vy[i] + h * ty, uz = vz[i] + h * tz;  // v(t+dt) = v' + dt/2 a(t+dt)
    } else {
      tx = fx[i], ty = fy[i], tz = fz[i];
      ux = vx[i], uy = vy[i], uz = vz[i];
    }
    if constexpr (!Drift) {
      vx[i] = ux, vy[i] = uy, vz[i] = uz;
    } else {
      const double ax = h * tx, ay = h * ty, az = h * tz;
      const double wx = ux + ax, wy = uy + ay, wz = uz + az;  // v' = v(t) + dt/2 a(t)
      vx[i] = wx, vy[i] = wy, vz[i] = wz;
      const double px = wx + ax, py = wy + ay, pz = wz + az;  // v~ = v' + dt/2 a(t)
      W[i] = Packed4{{px, py, pz, 0.0}};
      // The positions from the records (the state's x, y, z follow at the region's end,
      // sync_positions): a pass reads one 32-byte record instead of four arrays and
      // writes it alone.
      const double nx = wrap_once(s * P[i].v[0] + dts2 * wx, lx);
      const double ny = wrap_once(s * P[i].v[1] + dts2 * wy, ly);
      const double nz = wrap_once(s * P[i].v[2] + dts2 * wz, lz);
      P[i].v[0] = nx, P[i].v[1] = ny, P[i].v[2] = nz;
      const double d2 = (wx * wx + wy * wy + wz * wz) * (dts2 * dts2);
      md2 = std::max(md2, d2);
      mp2 = std::max(mp2, px * px + py * py + pz * pz);
      if constexpr (Near) {
        const double qx = mi.x(nx - sx1 * x1[i]), qy = mi.y(ny - sy1 * y1[i]), qz = mi.z(nz - sz1 * z1[i]);
        const double q2 = qx * qx + qy * qy + qz * qz;
        pr += d2 + q2;  // only to catch NaN or inf (any order gives a finite sum of finite terms)
        mn2 = std::max(mn2, q2);
      } else {
        const double qx = mi.x(nx - sx0 * x0[i]), qy = mi.y(ny - sy0 * y0[i]), qz = mi.z(nz - sz0 * z0[i]);
        const double u2 = qx * qx + qy * qy + qz * qz;
        pr += d2 + u2;
        mu2 = std::max(mu2, u2);
      }
    }
  }
  max_u2 = mu2, max_d2 = md2, max_p2 = mp2, max_n2 = mn2, probe = pr;
}

/// x, y, z of particles [begin, end) from their records P (kick_drift writes only those).
void sync_positions(const Packed4* __restrict P, double* __restrict x, double* __restrict y, double* __restrict z,
                    std::size_t begin, std::size_t end) {
#pragma omp simd
  for (std::size_t i = begin; i < end; ++i) x[i] = P[i].v[0], y[i] = P[i].v[1], z[i] = P[i].v[2];
}

/// The total forces of a domain's exported particles `ex`, F - gamma_b v~ from their
/// contact forces F and records W (kick_drift's expression, so its bits), into its block
/// of ghost forces gf (three per slot; 64-byte aligned, its length rounded up to whole
/// lines), for the other domain's drift_ghosts; before the kick, which zeroes F and, with
/// the next step's drift, writes no total forces of its own (the next kick does).
/// Streaming stores where the machine has them: the block's lines are in the reader's
/// cache from the step before, and a plain store waits for each of them to come back
/// (a cross-core transfer per line); a streaming store writes the line whole and goes on
/// (bench/core_transfer.cpp measures both kinds of store). Ends with a store fence, so that the release store that publishes
/// the block (publish_step) comes after it.
void write_ghost_forces(const std::vector<std::uint32_t>& ex, const KickInput& kin, const Packed4* __restrict W,
                        double* __restrict gf) {
  const std::size_t m = ex.size();
  const Packed4* __restrict F = kin.F;
  const double gb = kin.gamma_b;
#if defined(__AVX__)
  alignas(64) double buf[24];
  for (std::size_t k0 = 0; k0 < m; k0 += 8) {
    const std::size_t q = std::min<std::size_t>(8, m - k0);
    for (std::size_t u = 0; u < q; ++u) {
      const std::uint32_t i = ex[k0 + u];
      buf[3 * u] = F[i].v[0] - gb * W[i].v[0], buf[3 * u + 1] = F[i].v[1] - gb * W[i].v[1];
      buf[3 * u + 2] = F[i].v[2] - gb * W[i].v[2];
    }
    for (std::size_t u = 3 * q; u < 24; ++u) buf[u] = 0.0;  // the last block's padding
    const std::size_t quads = (3 * q + 3) / 4;
    for (std::size_t l = 0; l < quads; ++l) _mm256_stream_pd(gf + 3 * k0 + 4 * l, _mm256_load_pd(buf + 4 * l));
  }
  _mm_sfence();
#else
  for (std::size_t k = 0; k < m; ++k) {
    const std::uint32_t i = ex[k];
    gf[3 * k] = F[i].v[0] - gb * W[i].v[0], gf[3 * k + 1] = F[i].v[1] - gb * W[i].v[1];
    gf[3 * k + 2] = F[i].v[2] - gb * W[i].v[2];
  }
#endif
}

/// Domain d's ghost slots (threads > 1), advanced by a thread of another domain: the
/// owner's last kick and this step's first kick and drift of each particle exported
/// there, replayed from the slot's own state (position and radius in P, v' and 1/m in gv)
/// and the total force the owner's kick used (gf, three per slot, which the owner wrote
/// after that kick). The operations of kick_drift's kick and drift, in the same
/// order (the producer is compiled without contraction into FMA): the slots get the bits of
/// the owner's records (test GhostSlots.AdvancedInPlaceTheyHoldTheirParticlesRecordsToTheBit).
/// A step then moves 24 bytes a slot from the owner's cache to the reader's, where copying
/// the records moved 64 and wrote them into lines the reader held: at N = 6000 a 2-thread
/// step at a fixed box took 2-9 % less (producer/README_producer.md, "Threads").
void drift_ghosts(const NeighborList& list, std::size_t d, std::size_t n, const DriftConstants& c,
                  const double* __restrict gf, Packed4* __restrict gv, Packed4* __restrict P, Packed4* __restrict W) {
  const std::size_t b = list.ghost_offset(d), e = b + list.exports(d).size();
  const double hdt = c.hdt, s = c.s, dts2 = c.dts2, lx = c.lx, ly = c.ly, lz = c.lz;
#pragma omp simd
  for (std::size_t k = b; k < e; ++k) {
    const double tx = gf[3 * (k - b)], ty = gf[3 * (k - b) + 1], tz = gf[3 * (k - b) + 2];
    const double h = hdt * gv[k].v[3];
    const double vx = gv[k].v[0] + h * tx, vy = gv[k].v[1] + h * ty, vz = gv[k].v[2] + h * tz;  // the kick
    const double ax = h * tx, ay = h * ty, az = h * tz;  // the drift
    const double wx = vx + ax, wy = vy + ay, wz = vz + az;
    gv[k] = Packed4{{wx, wy, wz, gv[k].v[3]}};
    W[n + k] = Packed4{{wx + ax, wy + ay, wz + az, 0.0}};
    const Packed4 q = P[n + k];
    P[n + k] = Packed4{{wrap_once(s * q.v[0] + dts2 * wx, lx), wrap_once(s * q.v[1] + dts2 * wy, ly),
                        wrap_once(s * q.v[2] + dts2 * wz, lz), q.v[3]}};
  }
}

/// Copies domain d's exported particles' v' and 1/m into their ghost slots' state (after
/// a list build, with copy_ghosts for the records), from which drift_ghosts goes on.
void copy_ghost_velocities(const NeighborList& list, std::size_t d, const double* vx, const double* vy,
                           const double* vz, const double* im, Packed4* gv) {
  const std::vector<std::uint32_t>& ex = list.exports(d);
  Packed4* __restrict g = gv + list.ghost_offset(d);
  for (std::size_t k = 0; k < ex.size(); ++k) {
    const std::uint32_t i = ex[k];
    g[k] = Packed4{{vx[i], vy[i], vz[i], im[i]}};
  }
}

/// The largest |x - s0 x0|^2 (minimum image) over particles [begin, end): kick_drift's
/// u2, for steps whose drift loop bounded it instead.
double max_displacement2(const double* __restrict x, const double* __restrict y, const double* __restrict z,
                         const double* __restrict x0, const double* __restrict y0, const double* __restrict z0,
                         double sx0, double sy0, double sz0, const MinimumImage& mi, std::size_t begin,
                         std::size_t end) {
  double m = 0.0;
#pragma omp simd reduction(max : m)
  for (std::size_t i = begin; i < end; ++i) {
    const double ux = mi.x(x[i] - sx0 * x0[i]), uy = mi.y(y[i] - sy0 * y0[i]), uz = mi.z(z[i] - sz0 * z0[i]);
    m = std::max(m, ux * ux + uy * uy + uz * uz);
  }
  return m;
}

}  // namespace

StepReport Dynamics::step(double scale_new, double scale_mid, double rate_new, bool observe) {
  const StepBox b{scale_new, scale_mid, rate_new};
  StepReport rep;
  advance(&b, 1, observe, std::numeric_limits<double>::infinity(), rep);
  return rep;
}

namespace {

/// What a step's drift and plan need of its box (Dynamics::advance): the affine scale s and
/// s2 dt of the drift, the new box, the scales since the Verlet list's and the near list's
/// builds, and the near list's reference positions (the Verlet list's without one).
struct StepGeometry {
  Box box;
  DriftConstants consts;
  double s1 = 1.0;  // the largest scale since the near list's build
  const double *x1 = nullptr, *y1 = nullptr, *z1 = nullptr;
};

StepGeometry step_geometry(const Dynamics::StepBox& sb, double scale_prev, const Vec3& ref_edges, double dt,
                           const NeighborList& list, const NearList* near, const Vec3& near_edges) {
  const Box box({ref_edges[0] * sb.scale_new, ref_edges[1] * sb.scale_new, ref_edges[2] * sb.scale_new});
  const double lx = box.edge(0), ly = box.edge(1), lz = box.edge(2);
  // Affine image of the lists' reference positions, for the rebuild tests.
  const Vec3& e0 = list.ref_edges();
  const Vec3& e1 = near ? near_edges : e0;
  StepGeometry g{box,
                 DriftConstants{0.5 * dt, sb.scale_new / scale_prev, dt * (sb.scale_new / sb.scale_mid), lx, ly, lz,
                                lx / e0[0], ly / e0[1], lz / e0[2], lx / e1[0], ly / e1[1], lz / e1[2],
                                MinimumImage(box)}};
  g.s1 = std::max({g.consts.sx1, g.consts.sy1, g.consts.sz1});
  g.x1 = near ? near->ref_x().data() : list.ref_x().data();
  g.y1 = near ? near->ref_y().data() : list.ref_y().data();
  g.z1 = near ? near->ref_z().data() : list.ref_z().data();
  return g;
}

}  // namespace

std::size_t Dynamics::advance(const StepBox* boxes, std::size_t count, bool observe_last, double stop_displacement,
                              StepReport& last) {
  const std::size_t n = p_.size(), nd = list_.domains();
  const double dt = prm_.contact.dt, hdt = 0.5 * dt, gb = prm_.gamma_b;
  const bool balance = nd > 1 && prm_.balance_domains;
  using Clock = std::chrono::steady_clock;
  own_order_valid_ = false;
  last = StepReport{};
  std::size_t done = 0;
  while (done < count) {
    if (nd > 1 && steps_ > 0 && steps_ % kRepartitionSteps == 0) repartition();
    // A segment of steps in one parallel region, up to the next repartition.
    const std::size_t seg = std::min<std::size_t>(
        count - done, static_cast<std::size_t>(kRepartitionSteps - steps_ % kRepartitionSteps));
    const std::int64_t first = steps_;
    // Buffers for the forces (grow-only; their size changes only with a list rebuild, which
    // sizes them again below) and the observed step's sums.
    prepare_force_buffers(n + list_.ghosts(), nd, force_);
    if (observe_last && row_sums_.size() != n) row_sums_.resize(n);

    double* __restrict vx = p_.vx.data();
    double* __restrict vy = p_.vy.data();
    double* __restrict vz = p_.vz.data();
    double* __restrict fx = p_.fx.data();
    double* __restrict fy = p_.fy.data();
    double* __restrict fz = p_.fz.data();
    const double* __restrict im = p_.inv_mass.data();
    // The next step's first kick and drift, in the same pass as this step's last kick
    // (kick_drift): its arrays and constants, whether it tests the near list's
    // displacement, and the maxima it accumulates into.
    struct NextDrift {
      const DriftArrays* arrays;
      const DriftConstants* consts;
      bool near;
      StepMaxima* maxima;
    };
    const DriftConstants kick_consts{hdt, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, MinimumImage(box_)};
    // The forces and the final kick of domain d's particles (no other thread writes those
    // forces): background medium on the velocity relative to the affine flow,
    // v(t+dt) = v' + dt/2 a(t+dt); with `next`, the next step's drift of them too. Then the
    // forces of its particles that other domains read, for drift_ghosts, and the step
    // number of those forces (force_done_).
    auto forces_and_kick = [&](std::size_t d, const PairForceInput& in, NearList* near_list, bool build_near,
                               ContactSums* row_sums, bool own_zeroed, std::int64_t k, const NextDrift* next) {
      if (build_near) near_list->build_domain(in, list_, d);
      contact_forces_domain(in, list_, prm_.contact, d, force_[d], row_sums, near_list, own_zeroed);
      const KickInput kin{force_[d].data(), gb};
      // The exported particles' total forces first (kick_drift's expression, so the same
      // bits), while the contact forces and v~ are still there.
      if (nd > 1) write_ghost_forces(list_.exports(d), kin, vel4_.data(), ghost_forces(d));
      for (int sp = 0; sp < 2; ++sp) {
        std::size_t begin, end;
        list_.range(d, sp, begin, end);
        if (next == nullptr) {
          // The records as they are now (a list build in this step may have moved them).
          const DriftArrays kick_arrays{vx, vy, vz, fx, fy, fz, im, pos4_.data(), vel4_.data(),
                                        nullptr, nullptr, nullptr, nullptr, nullptr, nullptr};
          StepMaxima none;
          kick_drift<true, false, false>(kick_arrays, kick_consts, kin, begin, end, none.u2, none.d2, none.p2,
                                         none.n2, none.probe);
        } else {
          StepMaxima& m = *next->maxima;
          if (next->near)
            kick_drift<true, true, true>(*next->arrays, *next->consts, kin, begin, end, m.u2, m.d2, m.p2, m.n2,
                                         m.probe);
          else
            kick_drift<true, true, false>(*next->arrays, *next->consts, kin, begin, end, m.u2, m.d2, m.p2, m.n2,
                                          m.probe);
        }
      }
      if (nd > 1) publish_step(force_done_[d].step, k);
    };
    // Domain d's ghost slots are advanced by the thread of the domain after it
    // (drift_ghosts), or, after a list build, copied by d's own (ghosts_stale_).
    auto advancer = [nd](std::size_t d) { return (d + 1) % nd; };
    // Before the pair loop, the slots this thread neither wrote nor advanced: one block
    // instead of a miss at each partner's first read (two domains: none, but after a build).
    auto prefetch_other_ghosts = [&](std::size_t tid, std::size_t nt, bool copied) {
      for (std::size_t d = 0; d < nd; ++d)
        if (d % nt != tid && (copied || advancer(d) % nt != tid)) {
          prefetch_ghosts(list_, d, n, pos4_.data());
          prefetch_ghosts(list_, d, n, vel4_.data());
        }
    };

    // The segment's steps in one parallel region: each thread drifts the particles of its
    // domains (neighbor_list.hpp), whose forces it computes and whose records it writes, so
    // they stay in its core's cache, and advances the ghost slots it reads (after a list
    // build: copies its records that other domains read into their slots instead). After
    // the step's one barrier every thread reduces the drift's maxima in thread order and
    // makes the same plan (plan_step, a pure function of them and of state that every
    // thread keeps alike); unless it rebuilds the Verlet list or needs the exact Verlet
    // test, each thread goes on to its domains' forces and kick, and to the next step,
    // whose first kick and drift of its particles run in the same pass as this kick
    // (kick_drift) when the region makes that step. With two threads nothing else waits
    // between the steps: a thread advances the other's ghost slots once that thread's kick
    // has written the forces (force_done_), after its own drift. A step that rebuilds the
    // Verlet list or needs the exact test ends the region after its plan and finishes
    // below (the list build runs parallel regions of its own); the next step starts a new
    // region. The members that change from step to step
    // are kept per thread in the region and set after it.
    struct Out {
      std::size_t steps = 0;     // steps completed in the region
      bool open = false;         // one more step drifted and planned, to finish outside
      StepPlan plan;             // the plan of the last step drifted
      double scale = 1.0;        // the box scale before that step
      bool near_stale = true, zeroed = false, copied = false;
      Vec3 near_edges{0.0, 0.0, 0.0};
      std::int64_t near_builds = 0;
      double margin = 0.0;
      std::size_t timed = 0;     // steps whose busy time the balancer got
    } out;
    StepMaxima* const red = drift_max_.data();
    const bool observe_in_segment = observe_last && done + seg == count;
#pragma omp parallel num_threads(prm_.threads)
    {
      const auto nt = static_cast<std::size_t>(omp_get_num_threads());
      const auto tid = static_cast<std::size_t>(omp_get_thread_num());
      const bool flags = nd == 2 && nt == 2;  // else a barrier ends each step
      double scale = scale_;
      bool near_stale = near_stale_, zeroed = forces_zeroed_, copy_state = ghosts_stale_;
      Vec3 near_edges = near_ ? near_->ref_edges() : Vec3{0.0, 0.0, 0.0};
      std::int64_t near_builds = 0;
      double margin = margin_;
      std::size_t timed = 0;
      StepPlan pl;
      std::size_t j = 0;
      bool open = false;
      Packed4* __restrict P = pos4_.data();
      Packed4* __restrict W = vel4_.data();
      // Whether this step's first kick and drift of the thread's own particles ran in the
      // last step's kick pass (kick_drift), and the maxima they gave.
      bool drifted = false;
      StepMaxima drifted_max;
      for (; j < seg; ++j) {
        const StepBox& sb = boxes[done + j];
        const std::int64_t k = first + static_cast<std::int64_t>(j) + 1;  // this step's number
        const bool near = near_.has_value() && !near_stale;
        const StepGeometry g = step_geometry(sb, scale, ref_edges_, dt, list_, near ? &*near_ : nullptr, near_edges);
        const Clock::time_point t0 = balance ? Clock::now() : Clock::time_point{};
        StepMaxima m = drifted_max;
        if (!drifted) {
          const DriftArrays arrays{vx, vy, vz, fx, fy, fz, im, P, W, list_.ref_x().data(), list_.ref_y().data(),
                                   list_.ref_z().data(), g.x1, g.y1, g.z1};
          for (std::size_t d = tid; d < nd; d += nt) {
            for (int sp = 0; sp < 2; ++sp) {
              std::size_t begin, end;
              list_.range(d, sp, begin, end);
              if (near)
                kick_drift<false, true, true>(arrays, g.consts, KickInput{}, begin, end, m.u2, m.d2, m.p2, m.n2,
                                              m.probe);
              else
                kick_drift<false, true, false>(arrays, g.consts, KickInput{}, begin, end, m.u2, m.d2, m.p2, m.n2,
                                               m.probe);
            }
            if (nd > 1 && copy_state) {  // after a build (and again below if this step rebuilds)
              copy_ghosts(list_, d, n, P);
              copy_ghosts(list_, d, n, W);
              copy_ghost_velocities(list_, d, vx, vy, vz, im, ghost_vel_.data());
            }
          }
        }
        Clock::duration waited{};
        if (nd > 1 && !copy_state)
          for (std::size_t d = 0; d < nd; ++d)
            if (advancer(d) % nt == tid) {
              if (flags && force_done_[d].step.load(std::memory_order_acquire) < k - 1) {
                const Clock::time_point w0 = balance ? Clock::now() : Clock::time_point{};
                wait_for_step(force_done_[d].step, k - 1);
                if (balance) waited = Clock::now() - w0;
              }
              drift_ghosts(list_, d, n, g.consts, ghost_forces(d), ghost_vel_.data(), P, W);
            }
        StepMaxima* const r = red + (static_cast<std::size_t>(k) & 1u) * nt;  // two sets: see the flags
        r[tid] = m;
        const Clock::time_point t1 = balance ? Clock::now() : Clock::time_point{};
#pragma omp barrier
        StepMaxima all;
        for (std::size_t t = 0; t < nt; ++t) {  // thread order: every thread gets the same sums
          all.u2 = std::max(all.u2, r[t].u2), all.d2 = std::max(all.d2, r[t].d2);
          all.p2 = std::max(all.p2, r[t].p2), all.n2 = std::max(all.n2, r[t].n2);
          all.probe += r[t].probe;
        }
        const NearState ns{near_stale, near_edges, near ? near_->verlet_offset() : 0.0};
        pl = plan_step(all, near, g.s1, !near, sb.rate_new, g.box, ns);
        if (!pl.forces_in_region()) {  // the same step on every thread
          open = true;
          break;
        }
        if (pl.build_near) {
          // Every thread has planned (plan_step reads the near list's shell), and the
          // single's barrier is before any build_domain.
#pragma omp barrier
#pragma omp single
          near_->prepare(n, nd, pl.near_shell);
        }
        const Clock::time_point t2 = balance ? Clock::now() : Clock::time_point{};
        NearList* const near_list = pl.uses_near ? &*near_ : nullptr;
        PairForceInput in = force_input();
        in.box = g.box;
        in.strain_rate = sb.rate_new;
        in.touch_margin = pl.margin;
        const bool observe = observe_in_segment && j + 1 == seg;
        // The state the next step starts from, alike on every thread.
        const bool copied = copy_state, zeroed_before = zeroed;
        scale = sb.scale_new;
        margin = pl.margin;
        near_stale = pl.near_stale && !pl.build_near;
        if (pl.build_near) near_edges = g.box.edges(), ++near_builds;
        zeroed = true;
        copy_state = false;
        const bool stop = !(std::sqrt(pl.maxima.d2) <= stop_displacement);  // the caller stops after this step
        // The next step's drift in this step's kick pass, if the region makes that step.
        drifted = !stop && j + 1 < seg;
        drifted_max = StepMaxima{};
        const bool near_next = near_.has_value() && !near_stale;
        const StepGeometry g_next =
            drifted ? step_geometry(boxes[done + j + 1], scale, ref_edges_, dt, list_, near_next ? &*near_ : nullptr,
                                    near_edges)
                    : g;
        const DriftArrays arrays_next{vx, vy, vz, fx, fy, fz, im, P, W, list_.ref_x().data(), list_.ref_y().data(),
                                      list_.ref_z().data(), g_next.x1, g_next.y1, g_next.z1};
        const NextDrift next{&arrays_next, &g_next.consts, near_next, &drifted_max};
        if (nd > 1) prefetch_other_ghosts(tid, nt, copied);
        for (std::size_t d = tid; d < nd; d += nt)
          forces_and_kick(d, in, near_list, pl.build_near, observe ? row_sums_.data() : nullptr, zeroed_before, k,
                          drifted ? &next : nullptr);
        if (balance && nt == nd) {
          balancer_.record(tid, std::chrono::duration<double>((t1 - t0 - waited) + (Clock::now() - t2)).count());
          ++timed;
        }
        if (stop) {
          ++j;
          break;
        }
        if (!flags && j + 1 < seg) {
#pragma omp barrier
        }
      }
      // The state's positions from the records the drifts wrote (kick_drift).
      for (std::size_t d = tid; d < nd; d += nt)
        for (int sp = 0; sp < 2; ++sp) {
          std::size_t begin, end;
          list_.range(d, sp, begin, end);
          sync_positions(P, p_.x.data(), p_.y.data(), p_.z.data(), begin, end);
        }
      if (tid == 0) {
        out.steps = j, out.open = open, out.plan = pl, out.scale = scale;
        out.near_stale = near_stale, out.zeroed = zeroed, out.copied = copy_state;
        out.near_edges = near_edges, out.near_builds = near_builds, out.margin = margin, out.timed = timed;
      }
    }
    for (std::size_t t = 0; t < out.timed; ++t) balancer_.count_step();
    // The members, as after the region's last completed step.
    steps_ = first + static_cast<std::int64_t>(out.steps);
    done += out.steps;
    if (out.steps > 0) {
      const StepBox& sb = boxes[done - 1];
      scale_ = sb.scale_new;
      rate_ = sb.rate_new;
      box_ = Box({ref_edges_[0] * scale_, ref_edges_[1] * scale_, ref_edges_[2] * scale_});
      margin_ = out.margin;
      forces_zeroed_ = out.zeroed;
      ghosts_stale_ = out.copied;
      last.max_step_displacement = std::sqrt(out.plan.maxima.d2);
      last.rebuilt = false;
    }
    near_stale_ = out.near_stale;
    if (out.near_builds > 0) near_->set_reference_box(Box(out.near_edges), out.near_builds);
    if (!out.open) {
      if (out.steps > 0 && !(last.max_step_displacement <= stop_displacement)) break;  // the caller stops
      continue;
    }
    // The open step: drifted and planned in the region; it rebuilds the Verlet list, needs
    // the exact Verlet test, or is not finite.
    const StepBox& sb = boxes[done];
    const bool near = near_.has_value() && !near_stale_;
    const StepGeometry g =
        step_geometry(sb, out.scale, ref_edges_, dt, list_, near ? &*near_ : nullptr, near ? near_->ref_edges() : Vec3{});
    StepPlan plan = out.plan;
    ++steps_;
    ++done;
    scale_ = sb.scale_new;
    rate_ = sb.rate_new;
    box_ = g.box;
    last.rebuilt = false;
    last.max_step_displacement = plan.bad ? std::numeric_limits<double>::quiet_NaN() : std::sqrt(plan.maxima.d2);
    if (plan.bad) {  // the caller stops: nothing below is meaningful
      ghosts_stale_ = true;  // no forces were written for drift_ghosts: a further step copies
      break;
    }
    if (plan.exact_needed) {
      // The drift loop computed the displacement since the near list's build only; its
      // bound on the displacement since the Verlet list's build (plan_step) did not pass:
      // the exact maximum, in a pass of its own (the last steps of a Verlet list).
      const double* x = p_.x.data();
      const double* y = p_.y.data();
      const double* z = p_.z.data();
      const double* x0 = list_.ref_x().data();
      const double* y0 = list_.ref_y().data();
      const double* z0 = list_.ref_z().data();
      const DriftConstants& c = g.consts;
      double max_u2 = 0.0;
#pragma omp parallel num_threads(prm_.threads) reduction(max : max_u2)
      {
        const auto nt = static_cast<std::size_t>(omp_get_num_threads());
        for (std::size_t d = static_cast<std::size_t>(omp_get_thread_num()); d < nd; d += nt)
          for (int sp = 0; sp < 2; ++sp) {
            std::size_t begin, end;
            list_.range(d, sp, begin, end);
            max_u2 = std::max(max_u2,
                              max_displacement2(x, y, z, x0, y0, z0, c.sx0, c.sy0, c.sz0, c.mi, begin, end));
          }
      }
      StepMaxima exact = plan.maxima;
      exact.u2 = max_u2;
      const NearState ns{near_stale_, near ? near_->ref_edges() : Vec3{}, near ? near_->verlet_offset() : 0.0};
      plan = plan_step(exact, near, g.s1, true, rate_, box_, ns);
    }
    if (plan.rebuild) {
      build_list();
      prepare_force_buffers(n + list_.ghosts(), nd, force_);
    }
    if (plan.build_near) near_->prepare(n, nd, plan.near_shell);
    NearList* const near_list = plan.uses_near ? &*near_ : nullptr;
    PairForceInput in = force_input();  // the records may have moved (build_list)
    in.touch_margin = plan.margin;
    const bool copied = out.copied || plan.rebuild;
    const bool observe = observe_last && done == count;
    const bool zeroed = forces_zeroed_;
    const std::int64_t k = steps_;
#pragma omp parallel num_threads(prm_.threads)
    {
      const auto nt = static_cast<std::size_t>(omp_get_num_threads());
      const auto tid = static_cast<std::size_t>(omp_get_thread_num());
      if (nd > 1) {
        if (plan.rebuild) {  // new ghost slots (else the region's copies or advances stand)
          for (std::size_t d = tid; d < nd; d += nt) {
            copy_ghosts(list_, d, n, pos4_.data());
            copy_ghosts(list_, d, n, vel4_.data());
            copy_ghost_velocities(list_, d, vx, vy, vz, im, ghost_vel_.data());
          }
#pragma omp barrier
        }
        prefetch_other_ghosts(tid, nt, copied);
      }
      for (std::size_t d = tid; d < nd; d += nt)
        forces_and_kick(d, in, near_list, plan.build_near, observe ? row_sums_.data() : nullptr, zeroed, k, nullptr);
    }
    last.rebuilt = plan.rebuild;
    ghosts_stale_ = false;  // copied in this step, or advanced
    margin_ = plan.margin;
    near_stale_ = plan.near_stale && !plan.build_near;
    forces_zeroed_ = true;
    if (plan.build_near) near_->set_reference_box(box_);
    if (!(last.max_step_displacement <= stop_displacement)) break;  // the caller stops
  }
  if (observe_last && done == count) {
    sums_ = sum_rows(row_sums_.data(), n);
    double e = 0.0;
    for (std::size_t i = 0; i < n; ++i)
      e += 0.5 * p_.mass[i] * (p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
    ekin_ = e;
  }
  return done;
}

Dynamics::StepPlan Dynamics::plan_step(const StepMaxima& m, bool near, double s1, bool u2_exact, double rate,
                                       const Box& box, const NearState& ns) const {
  StepPlan pl;
  pl.maxima = m;
  pl.bad = !std::isfinite(m.probe);
  if (pl.bad) return pl;
  const double dt = prm_.contact.dt;
  // |alpha_dot| dt/2 <= (2 max|v~| + |rate| 2 r_max) dt/2, with a little headroom.
  pl.margin = 1.01 * (std::sqrt(m.p2) + std::abs(rate) * r_max_) * dt;
  const double verlet_allowed = list_.allowed_displacement(box, pl.margin);
  double u2 = m.u2;
  if (near && !u2_exact) {
    // The drift loop computed the displacement since the near list's build only. Since the
    // Verlet list's build it is at most that plus the near build's offset from it (scaled
    // by the box since): where that bound passes with room for round-off, so does the
    // exact test; elsewhere the caller computes the exact maximum and plans again. Either
    // way the decision is the exact test's.
    const double bound = std::sqrt(m.n2) + s1 * ns.offset;
    if (!(bound < verlet_allowed * (1.0 - 1e-9))) {
      pl.exact_needed = true;
      return pl;
    }
    u2 = 0.0;
  }
  pl.rebuild = !(std::sqrt(u2) < verlet_allowed);
  // A rebuilt Verlet list makes the near list stale (it is a subset of the list it was
  // filtered from); so does the near list's own displacement test.
  pl.near_stale =
      ns.stale || pl.rebuild ||
      (near && !(std::sqrt(m.n2) < list_.allowed_displacement(ns.edges, near_->built_shell(), box, pl.margin)));
  // A stale near list is rebuilt only where it pays: when it would last a few steps at this
  // step's drift (and so holds this step's pairs within the touch margin). Where the
  // nominal shell would not, the build's shell widens to what would, up to a fraction of
  // the skin: at delta = 0.15 the fastest small particles' drift failed the nominal shell
  // in ~30 % of the loading cycle's steps (bench schedule, N = 6000, X_S = 0.1), which then
  // ran over the Verlet list. In a hot gas (the random start) even that shell would be
  // rebuilt every step, a filter pass more than the pair loop's own; there the step runs
  // over the Verlet list instead (the same forces).
  if (near_.has_value()) {
    const double near_need = kNearShellSlack * (pl.margin + 2.0 * kNearMinSteps * std::sqrt(m.d2));
    pl.near_shell = std::max(near_->shell(), near_need);
    pl.build_near = pl.near_stale && near_need < std::max(near_->shell(), kNearMaxShell * list_.skin());
    pl.uses_near = pl.build_near || !pl.near_stale;
  }
  return pl;
}

}  // namespace jamlines::producer
