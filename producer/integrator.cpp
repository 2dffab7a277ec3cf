// integrator: the velocity-Verlet step with affine box motion (see integrator.hpp).
#include "producer/integrator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <omp.h>

#include "producer/periodic.hpp"

namespace jamlines::producer {

Dynamics::Dynamics(Particles particles, const Box& box, const DynamicsParams& params)
    : p_(std::move(particles)),
      prm_(params),
      ref_edges_(box.edges()),
      box_(box),
      list_(params.skin, params.threads) {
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
  list_.build(p_, box_);
  compute_contact_forces();
  for (std::size_t i = 0; i < n; ++i) {
    double fx, fy, fz;
    sum_forces(i, fx, fy, fz);
    p_.fx[i] = fx - prm_.gamma_b * vel4_[i].v[0];
    p_.fy[i] = fy - prm_.gamma_b * vel4_[i].v[1];
    p_.fz[i] = fz - prm_.gamma_b * vel4_[i].v[2];
  }
}

void Dynamics::pack_positions() {
  const std::size_t n = p_.size();
  pos4_.resize(n);
  for (std::size_t i = 0; i < n; ++i) pos4_[i] = Packed4{{p_.x[i], p_.y[i], p_.z[i], p_.radius[i]}};
}

void Dynamics::restore(const Particles& state, double scale, double rate) {
  p_ = state;
  scale_ = scale;
  rate_ = rate;
  box_ = Box({ref_edges_[0] * scale, ref_edges_[1] * scale, ref_edges_[2] * scale});
  pack_positions();
  vel4_.resize(p_.size());
  list_.build(p_, box_);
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
  contact_forces(force_input(), list_, prm_.contact, prm_.threads, force_, observe ? &sums_ : nullptr);
}

inline void Dynamics::sum_forces(std::size_t i, double& fx, double& fy, double& fz) const {
  // Chunk buffers in chunk order: a fixed order, reproducible for a fixed thread count.
  fx = force_[0][i].v[0], fy = force_[0][i].v[1], fz = force_[0][i].v[2];
  for (std::size_t c = 1; c < force_.size(); ++c) fx += force_[c][i].v[0], fy += force_[c][i].v[1], fz += force_[c][i].v[2];
}

StepReport Dynamics::step(double scale_new, double scale_mid, double rate_new, bool observe) {
  StepReport rep;
  const std::size_t n = p_.size();
  const double dt = prm_.contact.dt, hdt = 0.5 * dt;
  const double s = scale_new / scale_;
  const double dts2 = dt * (scale_new / scale_mid);
  const Box box_new({ref_edges_[0] * scale_new, ref_edges_[1] * scale_new, ref_edges_[2] * scale_new});
  const double lx = box_new.edge(0), ly = box_new.edge(1), lz = box_new.edge(2);
  // Affine image of the list's reference positions, for the rebuild test.
  const Vec3& e0 = list_.ref_edges();
  const double sx0 = lx / e0[0], sy0 = ly / e0[1], sz0 = lz / e0[2];
  const MinimumImage mi(box_new);

  double* __restrict x = p_.x.data();
  double* __restrict y = p_.y.data();
  double* __restrict z = p_.z.data();
  double* __restrict vx = p_.vx.data();
  double* __restrict vy = p_.vy.data();
  double* __restrict vz = p_.vz.data();
  double* __restrict fx = p_.fx.data();
  double* __restrict fy = p_.fy.data();
  double* __restrict fz = p_.fz.data();
  const double* __restrict im = p_.inv_mass.data();
  const double* __restrict rad = p_.radius.data();
  Packed4* __restrict P = pos4_.data();
  Packed4* __restrict W = vel4_.data();
  const double* __restrict x0 = list_.ref_x().data();
  const double* __restrict y0 = list_.ref_y().data();
  const double* __restrict z0 = list_.ref_z().data();

  double max_u2 = 0.0, max_d2 = 0.0, max_p2 = 0.0;
  double probe = 0.0;  // a sum only to catch NaN or inf (any order gives a finite sum of finite terms)
#pragma omp parallel for simd num_threads(prm_.threads) schedule(static) reduction(max : max_u2, max_d2, max_p2) \
    reduction(+ : probe)
  for (std::size_t i = 0; i < n; ++i) {
    const double h = hdt * im[i];
    const double ax = h * fx[i], ay = h * fy[i], az = h * fz[i];
    const double wx = vx[i] + ax, wy = vy[i] + ay, wz = vz[i] + az;  // v' = v(t) + dt/2 a(t)
    vx[i] = wx, vy[i] = wy, vz[i] = wz;
    const double px = wx + ax, py = wy + ay, pz = wz + az;  // v~ = v' + dt/2 a(t)
    W[i] = Packed4{{px, py, pz, 0.0}};
    const double nx = wrap_once(s * x[i] + dts2 * wx, lx);
    const double ny = wrap_once(s * y[i] + dts2 * wy, ly);
    const double nz = wrap_once(s * z[i] + dts2 * wz, lz);
    x[i] = nx, y[i] = ny, z[i] = nz;
    P[i] = Packed4{{nx, ny, nz, rad[i]}};
    const double ux = mi.x(nx - sx0 * x0[i]), uy = mi.y(ny - sy0 * y0[i]), uz = mi.z(nz - sz0 * z0[i]);
    const double u2 = ux * ux + uy * uy + uz * uz;
    const double d2 = (wx * wx + wy * wy + wz * wz) * (dts2 * dts2);
    probe += d2 + u2;
    max_u2 = std::max(max_u2, u2);
    max_d2 = std::max(max_d2, d2);
    max_p2 = std::max(max_p2, px * px + py * py + pz * pz);
  }
  scale_ = scale_new;
  rate_ = rate_new;
  box_ = box_new;
  const bool bad = !std::isfinite(probe);
  rep.max_step_displacement = bad ? std::numeric_limits<double>::quiet_NaN() : std::sqrt(max_d2);
  if (bad) return rep;  // the caller stops: nothing below is meaningful
  // |alpha_dot| dt/2 <= (2 max|v~| + |rate| 2 r_max) dt/2, with a little headroom.
  margin_ = 1.01 * (std::sqrt(max_p2) + std::abs(rate_) * r_max_) * dt;
  if (!(std::sqrt(max_u2) < list_.allowed_displacement(box_, margin_))) {
    list_.build(p_, box_);
    rep.rebuilt = true;
  }
  // One parallel region for the force loop and the final kick (one fork/join less per
  // step): each thread runs its force chunks, then, after the barrier, its share of
  // particles sums the chunk buffers in chunk order (reproducible for a thread count),
  // adds the background medium on the velocity relative to the affine flow, and kicks:
  // v(t+dt) = v' + dt/2 a(t+dt). The kick loops end without their own barrier (nowait):
  // the end of the region is one.
  const PairForceInput in = force_input();
  prepare_force_buffers(n, prm_.threads, force_);
  const std::size_t nch = force_.size();
  part_sums_.assign(nch, ContactSums{});
  const double gb = prm_.gamma_b;
  const Packed4* __restrict F0 = force_[0].data();
  const Packed4* __restrict F1 = nch > 1 ? force_[1].data() : nullptr;
#pragma omp parallel num_threads(prm_.threads)
  {
    const auto nt = static_cast<std::size_t>(omp_get_num_threads());
    for (std::size_t c = static_cast<std::size_t>(omp_get_thread_num()); c < nch; c += nt)
      contact_forces_chunk(in, list_, prm_.contact, c, nch, force_[c], observe ? &part_sums_[c] : nullptr);
#pragma omp barrier
    if (nch == 1) {
#pragma omp for simd schedule(static) nowait
      for (std::size_t i = 0; i < n; ++i) {
        const double tx = F0[i].v[0] - gb * W[i].v[0], ty = F0[i].v[1] - gb * W[i].v[1];
        const double tz = F0[i].v[2] - gb * W[i].v[2];
        fx[i] = tx, fy[i] = ty, fz[i] = tz;
        const double h = hdt * im[i];
        vx[i] += h * tx, vy[i] += h * ty, vz[i] += h * tz;
      }
    } else if (nch == 2) {
#pragma omp for simd schedule(static) nowait
      for (std::size_t i = 0; i < n; ++i) {
        const double tx = (F0[i].v[0] + F1[i].v[0]) - gb * W[i].v[0];
        const double ty = (F0[i].v[1] + F1[i].v[1]) - gb * W[i].v[1];
        const double tz = (F0[i].v[2] + F1[i].v[2]) - gb * W[i].v[2];
        fx[i] = tx, fy[i] = ty, fz[i] = tz;
        const double h = hdt * im[i];
        vx[i] += h * tx, vy[i] += h * ty, vz[i] += h * tz;
      }
    } else {
#pragma omp for schedule(static) nowait
      for (std::size_t i = 0; i < n; ++i) {
        double tx = F0[i].v[0] + F1[i].v[0], ty = F0[i].v[1] + F1[i].v[1], tz = F0[i].v[2] + F1[i].v[2];
        for (std::size_t c = 2; c < nch; ++c) tx += force_[c][i].v[0], ty += force_[c][i].v[1], tz += force_[c][i].v[2];
        tx -= gb * W[i].v[0], ty -= gb * W[i].v[1], tz -= gb * W[i].v[2];
        fx[i] = tx, fy[i] = ty, fz[i] = tz;
        const double h = hdt * im[i];
        vx[i] += h * tx, vy[i] += h * ty, vz[i] += h * tz;
      }
    }
  }
  if (observe) add_sums(part_sums_, sums_);
  if (observe) {
    double e = 0.0;
    for (std::size_t i = 0; i < n; ++i) e += 0.5 * p_.mass[i] * (vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i]);
    ekin_ = e;
  }
  return rep;
}

}  // namespace jamlines::producer
