// pair_forces: half-list contact force loop with per-chunk buffers (Newton's third law).
#include "producer/pair_forces.hpp"

#include <cmath>
#include <cstring>
#include <omp.h>

#include "producer/periodic.hpp"

namespace jamlines::producer {

namespace {

// One pair's arithmetic, written once for 4-wide vectors (GCC/Clang vector extensions:
// one AVX instruction per line where the target has AVX, two SSE2 ones otherwise). The
// order of every operation is fixed, so the result does not depend on the target.
typedef double v4d __attribute__((vector_size(32)));
typedef long long v4l __attribute__((vector_size(32)));

inline v4d load(const Packed4& p) {
  v4d a;
  std::memcpy(&a, p.v, sizeof a);
  return a;
}
inline void store(Packed4& p, v4d a) { std::memcpy(p.v, &a, sizeof a); }

/// The touching pairs of one particle (at most the list stride).
struct TouchBuffer {
  explicit TouchBuffer(std::size_t cap) : storage(cap), r2v(cap), jv(cap), d(storage.data()), r2(r2v.data()), j(jv.data()) {}
  std::vector<v4d> storage;
  std::vector<double> r2v;
  std::vector<std::uint32_t> jv;
  v4d* d;
  double* r2;
  std::uint32_t* j;
};

/// Forces of the listed pairs (i, j < i) on i, accumulated in registers and added to
/// out[i]; each is subtracted from out[j]. Periodic = false skips the minimum image: valid
/// when i lies at least r_i + r_max from every face, because then every partner j that can
/// touch i is its own nearest image (a pair that needed a shift is far apart and
/// contributes nothing), and the touching pairs get bit-identical separations either way.
///
/// Two passes: the first computes every listed separation and appends the touching pairs
/// to a small buffer without a branch; the second evaluates only those. A branch on
/// "touching" inside one loop is mispredicted for a third to half of the pairs and each
/// miss also stalls the long sqrt/div chain of the next pair: the split is ~1.5x faster.
/// The touching pairs keep their list order (ascending j), so the sums do not change.
template <class Model, bool Periodic, bool Observe>
inline void pair_range(const PairForceInput& in, const typename Model::Params& prm, v4d L, v4d H, std::size_t i,
                       const std::uint32_t* __restrict nb, std::uint32_t cnt, Packed4* __restrict out,
                       TouchBuffer& buf, ContactSums& sums) {
  const Packed4* __restrict P = in.position;
  const Packed4* __restrict V = in.velocity;
  const double rate = in.strain_rate;
  const double margin = in.touch_margin;
  const v4d pi = load(P[i]), vi = load(V[i]);
  const v4l xyz = {-1, -1, -1, 0};
  v4d* __restrict bd = buf.d;
  double* __restrict br2 = buf.r2;
  std::uint32_t* __restrict bj = buf.j;
  std::uint32_t m = 0;
  for (std::uint32_t k = 0; k < cnt; ++k) {
    const std::uint32_t j = nb[k];
    const v4d pj = load(P[j]);
    v4d d = pi - pj;  // lanes: x_ij (3), r_i - r_j (replaced by r_i + r_j below)
    if constexpr (Periodic) {
      d = d - (v4d)((v4l)(d > H) & (v4l)L);
      d = d + (v4d)((v4l)(d < -H) & (v4l)L);
    }
    const v4d sq = d * d;
    const double r2 = (sq[0] + sq[1]) + sq[2];
    const double rsum = pi[3] + pj[3];
    const double cut = rsum + margin;
    d[3] = rsum;
    bd[m] = d, br2[m] = r2, bj[m] = j;
    m += r2 < cut * cut ? 1u : 0u;  // touching during this step: keep
  }
  v4d fi = {0.0, 0.0, 0.0, 0.0};
  for (std::uint32_t q = 0; q < m; ++q) {
    const std::uint32_t j = bj[q];
    const v4d d = bd[q];
    const double r2 = br2[q], rsum = d[3];
    v4d f;
    if (r2 == 0.0) {  // coincident centres (random start): a fixed, antisymmetric direction
      const v4d w = vi - load(V[j]);
      f = v4d{Model::normal_force(prm, rsum, -w[0]), 0.0, 0.0, 0.0};
    } else {
      const double r = std::sqrt(r2);
      const double inv = 1.0 / r;
      const v4d w = (vi - load(V[j])) * d;
      const double vn = ((w[0] + w[1]) + w[2]) * inv;  // (v_i - v_j) . n_ij
      const double alpha = rsum - r;                   // overlap, SPEC.md 2
      const double alpha_dot = -vn - rate * r;         // affine relative velocity rate x_ij along n: rate r
      const double fn = Model::normal_force(prm, alpha, alpha_dot);
      f = (v4d)((v4l)(d * (fn * inv)) & xyz);
      if constexpr (Observe) {
        if (alpha > 0.0) {
          const double elastic = prm.kappa_n * alpha;
          ++sums.contacts;
          sums.potential_energy += 0.5 * elastic * alpha;
          sums.virial += elastic * r;
          sums.virial_damping += (fn - elastic) * r;
        }
      }
    }
    fi += f;
    store(out[j], load(out[j]) - f);
  }
  store(out[i], load(out[i]) + fi);
}

/// The particles begin, begin + step, begin + 2 step, ... (one chunk).
template <class Model, bool Observe>
void pair_loop(const PairForceInput& in, const NeighborList& list, const typename Model::Params& prm,
               std::size_t begin, std::size_t step, Packed4* __restrict out, ContactSums& sums) {
  const std::size_t end = in.n;
  TouchBuffer buf(list.stride());
  const Vec3& e = in.box.edges();
  const v4d L = {e[0], e[1], e[2], 0.0};
  const v4d H = {0.5 * e[0], 0.5 * e[1], 0.5 * e[2], 1e300};
  const Packed4* __restrict P = in.position;
  for (std::size_t i = begin; i < end; i += step) {
    // Interior particles (most of them) need no minimum image.
    const double c = P[i].v[3] + in.r_max + in.touch_margin;
    const double* x = P[i].v;
    const bool interior = x[0] >= c && x[0] <= e[0] - c && x[1] >= c && x[1] <= e[1] - c && x[2] >= c &&
                          x[2] <= e[2] - c;
    if (interior)
      pair_range<Model, false, Observe>(in, prm, L, H, i, list.neighbors(i), list.count(i), out, buf, sums);
    else
      pair_range<Model, true, Observe>(in, prm, L, H, i, list.neighbors(i), list.count(i), out, buf, sums);
  }
}

}  // namespace

void contact_forces_chunk(const PairForceInput& in, const NeighborList& list, const ContactModel::Params& model,
                          std::size_t chunk, std::size_t chunks, Packed4Array& out, ContactSums* sums) {
  std::memset(static_cast<void*>(out.data()), 0, in.n * sizeof(Packed4));
  // Chunk c takes every chunks-th particle from c: a half list stored at the larger index
  // has lists growing with the index, so contiguous ranges would give the last chunk
  // three times the pairs of the first.
  // Sums in a local (stack) object, copied once: chunk buffers of several threads side by
  // side in one vector would share cache lines, and every contact would move them.
  ContactSums local;
  if (sums) {
    pair_loop<ContactModel, true>(in, list, model, chunk, chunks, out.data(), local);
    *sums = local;
  } else {
    pair_loop<ContactModel, false>(in, list, model, chunk, chunks, out.data(), local);
  }
}

void prepare_force_buffers(std::size_t n, int chunks, std::vector<Packed4Array>& out) {
  const auto nch = static_cast<std::size_t>(chunks < 1 ? 1 : chunks);
  if (out.size() != nch) out.resize(nch);
  for (auto& o : out)
    if (o.size() != n) o.assign(n, Packed4{});
}

void add_sums(const std::vector<ContactSums>& part, ContactSums& sums) {
  sums = ContactSums{};
  for (const ContactSums& s : part) {  // chunk order: reproducible
    sums.potential_energy += s.potential_energy;
    sums.virial += s.virial;
    sums.virial_damping += s.virial_damping;
    sums.contacts += s.contacts;
  }
}

void contact_forces(const PairForceInput& in, const NeighborList& list, const ContactModel::Params& model,
                    int chunks, std::vector<Packed4Array>& out, ContactSums* sums) {
  prepare_force_buffers(in.n, chunks, out);
  const std::size_t nch = out.size();
  std::vector<ContactSums> part(nch);
  if (nch == 1) {
    contact_forces_chunk(in, list, model, 0, 1, out[0], sums ? &part[0] : nullptr);
  } else {
#pragma omp parallel num_threads(static_cast<int>(nch))
    {
      const auto nt = static_cast<std::size_t>(omp_get_num_threads());
      for (std::size_t c = static_cast<std::size_t>(omp_get_thread_num()); c < nch; c += nt)
        contact_forces_chunk(in, list, model, c, nch, out[c], sums ? &part[c] : nullptr);
    }
  }
  if (sums) add_sums(part, *sums);
}

}  // namespace jamlines::producer
