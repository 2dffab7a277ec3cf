// integrator: the velocity-Verlet step with affine box motion (see integrator.hpp).
#include "producer/integrator.hpp"

#include "formats/test_point.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include <fmt/core.h>

#include "producer/periodic.hpp"

namespace jamlines::producer {

Dynamics::Dynamics(Particles particles, const Box& box, const DynamicsParams& params)
    : p_(std::move(particles)), prm_(params), ref_edges_(box.edges()), box_(box), list_(params.skin) {
  if (params.near_shell > 0.0) near_.emplace(params.near_shell);  // --near-shell: run_setup.cpp
  const std::size_t n = p_.size();
  for (std::size_t i = 0; i < n; ++i) {
    p_.x[i] = wrap_once(p_.x[i], box_.edge(0));
    p_.y[i] = wrap_once(p_.y[i], box_.edge(1));
    p_.z[i] = wrap_once(p_.z[i], box_.edge(2));
    r_max_ = std::max(r_max_, p_.radius[i]);
  }
  pack_positions();
  vel4_.resize(n);
  for (std::size_t i = 0; i < n; ++i) vel4_[i] = Packed4{{p_.vx[i], p_.vy[i], p_.vz[i], 0.0}};  // v~ = v
  force_.assign(n, Packed4{});
  build_list();
  contact_forces_rows(force_input(), list_, prm_.contact, force_.data(), nullptr, nullptr, true);
  for (std::size_t i = 0; i < n; ++i) {
    p_.fx[i] = force_[i].v[0] - prm_.gamma_b * vel4_[i].v[0];
    p_.fy[i] = force_[i].v[1] - prm_.gamma_b * vel4_[i].v[1];
    p_.fz[i] = force_[i].v[2] - prm_.gamma_b * vel4_[i].v[2];
  }
  forces_zeroed_ = false;  // force_ holds these forces
}

void Dynamics::build_list() {
  test_point("list:build");  // a kill test's pause (formats/test_point.hpp); no-op otherwise
  list_.build(p_, box_);
  test_point("list:built");
  near_stale_ = true;  // a near list is a subset of the list it was filtered from
}

void Dynamics::pack_positions() {
  const std::size_t n = p_.size();
  pos4_.resize(n);
  for (std::size_t i = 0; i < n; ++i) pos4_[i] = Packed4{{p_.x[i], p_.y[i], p_.z[i], p_.radius[i]}};
}

void Dynamics::sync_positions() {
  const std::size_t n = p_.size();
  const Packed4* __restrict P = pos4_.data();
  double* __restrict x = p_.x.data();
  double* __restrict y = p_.y.data();
  double* __restrict z = p_.z.data();
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i) x[i] = P[i].v[0], y[i] = P[i].v[1], z[i] = P[i].v[2];
}

void Dynamics::restore(const Particles& state, double scale, double rate, std::int64_t steps) {
  steps_ = steps;
  scale_ = scale;
  rate_ = rate;
  box_ = Box({ref_edges_[0] * scale, ref_edges_[1] * scale, ref_edges_[2] * scale});
  p_ = state;
  pack_positions();
  vel4_.resize(p_.size());  // the next drift writes v~
  force_.assign(p_.size(), Packed4{});
  forces_zeroed_ = true;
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

namespace {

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
/// The kick's own inputs: the contact forces (zeroed as they are read) and gamma_b.
struct KickInput {
  Packed4* F = nullptr;
  double gamma_b = 0.0;
};

/// Particles [begin, end) through the end of one step and (Drift) the start of the next
/// (Dynamics::step, integrator.hpp). With Kick, the last kick of a step: the total force
/// F_contact - gamma_b v~ from the contact forces F (which it zeroes for the next step's
/// sums: the line is at hand), and v(t+dt) = v' + dt/2 a(t+dt); the force goes into (fx,
/// fy, fz) without Drift, and with it only into the drift: the state between two steps of
/// one advance() needs no stored force (the next kick writes it; the call's last step has
/// no Drift), which saves a store per component.
/// With Drift, the first kick and the drift of a step: v' = v(t) + dt/2 a(t) into (vx, vy,
/// vz), v~ into the records W, the new position into the records P only (the caller
/// copies them to the state when it needs them, Dynamics::sync_positions), with the maxima of one
/// step's drift (d2), of the predicted velocity (p2) and of the displacement since the
/// Verlet list's build (u2) or, with Near, since the near list's (n2; the caller bounds u2
/// from it, NearList::verlet_offset()). Kick and Drift together are one step's end and
/// the next one's start in one pass over the particles: the same operations as the two
/// passes, so the same bits (-ffp-contract=off), with one read of the arrays instead of
/// two (the step's arrays exceed a typical core's L2 at N = 6000). A function of its own
/// with its arrays as restrict locals: as a lambda (captures by reference) GCC vectorised
/// the drift with gathers.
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
      // The positions from the records (the state's x, y, z follow in sync_positions): a
      // pass reads one 32-byte record instead of four arrays and writes it alone.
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

/// The largest |x - s0 x0|^2 (minimum image) over the records P: kick_drift's u2, for
/// steps whose drift loop bounded it instead.
double max_displacement2(const Packed4* __restrict P, const double* __restrict x0, const double* __restrict y0,
                         const double* __restrict z0, double sx0, double sy0, double sz0, const MinimumImage& mi,
                         std::size_t n) {
  double m = 0.0;
#pragma omp simd reduction(max : m)
  for (std::size_t i = 0; i < n; ++i) {
    const double ux = mi.x(P[i].v[0] - sx0 * x0[i]), uy = mi.y(P[i].v[1] - sy0 * y0[i]),
                 uz = mi.z(P[i].v[2] - sz0 * z0[i]);
    m = std::max(m, ux * ux + uy * uy + uz * uz);
  }
  return m;
}

}  // namespace

/// What a step's drift and plan need of its box: the affine scale s and s2 dt of the
/// drift, the new box, the largest scale since the near list's build, and the reference
/// positions of the displacement test (the near list's when it is current, else the
/// Verlet list's).
struct Dynamics::StepGeometry {
  Box box;
  DriftConstants consts;
  bool near = false;  // the drift tests the displacement since the near list's build
  double s1 = 1.0;    // the largest scale since that build
  const double *x1 = nullptr, *y1 = nullptr, *z1 = nullptr;
};

StepReport Dynamics::step(double scale_new, double scale_mid, double rate_new, bool observe) {
  const StepBox b{scale_new, scale_mid, rate_new};
  StepReport rep;
  advance(&b, 1, observe, std::numeric_limits<double>::infinity(), rep);
  return rep;
}

std::size_t Dynamics::advance(const StepBox* boxes, std::size_t count, bool observe_last, double stop_displacement,
                              StepReport& last) {
  last = StepReport{};
  if (observe_last && row_sums_.size() != p_.size()) row_sums_.resize(p_.size());
  std::size_t done = 0;
  std::optional<StepMaxima> drifted;  // this step's drift, made in the last step's kick pass
  while (done < count) {
    const StepBox& sb = boxes[done];
    const StepGeometry g = geometry(sb);
    const StepMaxima m = drifted ? *drifted : drift(g);
    drifted.reset();
    const StepPlan pl = plan(m, g, sb.rate_new);
    ++steps_, ++done;
    scale_ = sb.scale_new, rate_ = sb.rate_new, box_ = g.box;
    last.max_step_displacement = pl.bad ? std::numeric_limits<double>::quiet_NaN() : std::sqrt(pl.maxima.d2);
    last.rebuilt = pl.rebuild;
    if (pl.bad) break;  // the caller stops: nothing below is meaningful
    rebuild_lists(pl);
    forces(pl, observe_last && done == count);
    const bool stop = !(last.max_step_displacement <= stop_displacement);
    if (stop || done == count) {
      kick();
      break;
    }
    drifted = kick_and_drift(geometry(boxes[done]));
  }
  sync_positions();
  if (observe_last && done == count) {
    sums_ = sum_rows(row_sums_.data(), p_.size());
    double e = 0.0;
    for (std::size_t i = 0; i < p_.size(); ++i)
      e += 0.5 * p_.mass[i] * (p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
    ekin_ = e;
  }
  return done;
}

Dynamics::StepGeometry Dynamics::geometry(const StepBox& sb) const {
  const double dt = prm_.contact.dt;
  const Box box({ref_edges_[0] * sb.scale_new, ref_edges_[1] * sb.scale_new, ref_edges_[2] * sb.scale_new});
  const bool near = near_.has_value() && !near_stale_;
  const double lx = box.edge(0), ly = box.edge(1), lz = box.edge(2);
  // Affine image of the lists' reference positions, for the rebuild tests.
  const Vec3& e0 = list_.ref_edges();
  const Vec3& e1 = near ? near_->ref_edges() : e0;
  StepGeometry g{box,
                 DriftConstants{0.5 * dt, sb.scale_new / scale_, dt * (sb.scale_new / sb.scale_mid), lx, ly, lz,
                                lx / e0[0], ly / e0[1], lz / e0[2], lx / e1[0], ly / e1[1], lz / e1[2],
                                MinimumImage(box)},
                 near};
  g.s1 = std::max({g.consts.sx1, g.consts.sy1, g.consts.sz1});
  g.x1 = near ? near_->ref_x().data() : list_.ref_x().data();
  g.y1 = near ? near_->ref_y().data() : list_.ref_y().data();
  g.z1 = near ? near_->ref_z().data() : list_.ref_z().data();
  return g;
}

namespace {
/// kick_drift's arrays for a step of geometry x1, y1, z1 (the near list's references or
/// the Verlet list's).
DriftArrays drift_arrays(Particles& p, Packed4Array& pos4, Packed4Array& vel4, const NeighborList& list,
                         const double* x1, const double* y1, const double* z1) {
  return DriftArrays{p.vx.data(),         p.vy.data(),         p.vz.data(),         p.fx.data(), p.fy.data(),
                     p.fz.data(),         p.inv_mass.data(),   pos4.data(),         vel4.data(), list.ref_x().data(),
                     list.ref_y().data(), list.ref_z().data(), x1,                  y1,          z1};
}
}  // namespace

Dynamics::StepMaxima Dynamics::drift(const StepGeometry& g) {
  const DriftArrays arr = drift_arrays(p_, pos4_, vel4_, list_, g.x1, g.y1, g.z1);
  StepMaxima m;
  if (g.near)
    kick_drift<false, true, true>(arr, g.consts, KickInput{}, 0, p_.size(), m.u2, m.d2, m.p2, m.n2, m.probe);
  else
    kick_drift<false, true, false>(arr, g.consts, KickInput{}, 0, p_.size(), m.u2, m.d2, m.p2, m.n2, m.probe);
  return m;
}

Dynamics::StepPlan Dynamics::plan(const StepMaxima& m, const StepGeometry& g, double rate) const {
  const NearState ns{near_stale_, g.near ? near_->ref_edges() : Vec3{}, g.near ? near_->verlet_offset() : 0.0};
  StepPlan pl = plan_step(m, g.near, g.s1, !g.near, rate, g.box, ns);
  if (!pl.exact_needed) return pl;
  // The drift loop computed the displacement since the near list's build only, and its
  // bound on the displacement since the Verlet list's build did not pass (plan_step): the
  // exact maximum, in a pass of its own (the last steps of a Verlet list).
  StepMaxima exact = pl.maxima;
  const DriftConstants& c = g.consts;
  exact.u2 = max_displacement2(pos4_.data(), list_.ref_x().data(), list_.ref_y().data(), list_.ref_z().data(), c.sx0,
                               c.sy0, c.sz0, c.mi, p_.size());
  return plan_step(exact, g.near, g.s1, true, rate, g.box, ns);
}

void Dynamics::rebuild_lists(const StepPlan& pl) {
  if (!pl.rebuild) return;
  sync_positions();  // the list is built from the state's positions
  build_list();
}

void Dynamics::forces(const StepPlan& pl, bool observe) {
  margin_ = pl.margin;
  const PairForceInput in = force_input();
  if (pl.build_near) {
    near_->prepare(p_.size(), pl.near_shell);
    near_->build(in, list_);
  }
  contact_forces_rows(in, list_, prm_.contact, force_.data(), observe ? row_sums_.data() : nullptr,
                      pl.uses_near ? &*near_ : nullptr, forces_zeroed_);
  near_stale_ = pl.near_stale && !pl.build_near;
}

void Dynamics::kick() {
  const DriftArrays arr = drift_arrays(p_, pos4_, vel4_, list_, nullptr, nullptr, nullptr);
  const DriftConstants c{0.5 * prm_.contact.dt, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, MinimumImage(box_)};
  StepMaxima none;
  kick_drift<true, false, false>(arr, c, KickInput{force_.data(), prm_.gamma_b}, 0, p_.size(), none.u2, none.d2,
                                 none.p2, none.n2, none.probe);
  forces_zeroed_ = true;
}

Dynamics::StepMaxima Dynamics::kick_and_drift(const StepGeometry& next) {
  const DriftArrays arr = drift_arrays(p_, pos4_, vel4_, list_, next.x1, next.y1, next.z1);
  const KickInput kin{force_.data(), prm_.gamma_b};
  StepMaxima m;
  if (next.near)
    kick_drift<true, true, true>(arr, next.consts, kin, 0, p_.size(), m.u2, m.d2, m.p2, m.n2, m.probe);
  else
    kick_drift<true, true, false>(arr, next.consts, kin, 0, p_.size(), m.u2, m.d2, m.p2, m.n2, m.probe);
  forces_zeroed_ = true;
  return m;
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
  // the skin, since at small delta the fastest small particles' drift fails the nominal
  // shell in a good part of the loading cycle's steps. In a hot gas (the random start) even that shell would be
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
