// elastic_forces: the pair loop at zero velocity over a Verlet list kept up to date.
#include "producer/elastic_forces.hpp"

#include <algorithm>
#include <cmath>

#include "producer/periodic.hpp"

namespace jamlines::producer {

ElasticForces::ElasticForces(const ContactModel::Params& model, double skin) : model_(model), list_(skin) {}

bool ElasticForces::moved_too_far(const Particles& p, const Box& box) const {
  const double allowed = list_.allowed_displacement(box);
  const double allowed2 = allowed * allowed;
  const std::vector<double>& x0 = list_.ref_x();
  const std::vector<double>& y0 = list_.ref_y();
  const std::vector<double>& z0 = list_.ref_z();
  double u2 = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double dx = p.x[i] - x0[i], dy = p.y[i] - y0[i], dz = p.z[i] - z0[i];
    u2 = std::max(u2, dx * dx + dy * dy + dz * dz);
  }
  return !(u2 < allowed2);  // NaN rebuilds too, and the pair loop then reports it
}

void ElasticForces::rebuild(Particles& p, const Box& box) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.x[i] = wrap_once(p.x[i], box.edge(0));
    p.y[i] = wrap_once(p.y[i], box.edge(1));
    p.z[i] = wrap_once(p.z[i], box.edge(2));
  }
  list_.build(p, box);
  stale_ = false;
}

void ElasticForces::pack(const Particles& p, const Box& box) {
  const std::size_t n = p.size();
  pos4_.resize(n);
  vel4_.assign(n, Packed4{});  // at rest: the dashpot term vanishes (contact_model.hpp)
  // Wrapped: the pair loop skips the minimum image for owners far from every face, which
  // holds only if their partners lie in [0, L) too.
  const double lx = box.edge(0), ly = box.edge(1), lz = box.edge(2);
  for (std::size_t i = 0; i < n; ++i)
    pos4_[i] = Packed4{{wrap_once(p.x[i], lx), wrap_once(p.y[i], ly), wrap_once(p.z[i], lz), p.radius[i]}};
}

ElasticSums ElasticForces::evaluate(Particles& p, const Box& box) {
  if (stale_ || moved_too_far(p, box)) rebuild(p, box);
  pack(p, box);
  PairForceInput in;
  in.position = pos4_.data();
  in.velocity = vel4_.data();
  in.n = p.size();
  in.r_max = p.radius.empty() ? 0.0 : *std::max_element(p.radius.begin(), p.radius.end());
  in.box = box;
  ContactSums sums;
  contact_forces(in, list_, model_, out_, &sums);
  const Packed4Array& f = out_;
  for (std::size_t i = 0; i < p.size(); ++i) p.fx[i] = f[i].v[0], p.fy[i] = f[i].v[1], p.fz[i] = f[i].v[2];
  ElasticSums e{sums.potential_energy, sums.virial, sums.contacts, 0.0};
  if (e.contacts > 0) e.rms_contact_force = std::sqrt(2.0 * model_.kappa_n * e.energy / static_cast<double>(e.contacts));
  return e;
}

}  // namespace jamlines::producer
