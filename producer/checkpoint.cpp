// checkpoint: a versioned little-endian binary file with a trailing checksum.
#include "producer/checkpoint.hpp"

#include "formats/test_point.hpp"

#include <bit>
#include <cstdio>
#include <cstring>
#include <fmt/core.h>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace jamlines::producer {

namespace {

static_assert(std::endian::native == std::endian::little, "checkpoints are written little-endian");
constexpr char kMagic[8] = {'J', 'L', 'C', 'K', 'P', 'T', '0', '1'};

/// FNV-1a over the payload: catches truncation and corruption, not tampering.
std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

class Out {
 public:
  template <class T>
  void pod(const T& v) {
    buf_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void str(const std::string& s) {
    pod<std::uint64_t>(s.size());
    buf_ += s;
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    pod<std::uint64_t>(v.size());
    buf_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  std::string& data() { return buf_; }

 private:
  std::string buf_;
};

class In {
 public:
  In(const std::string& data, const std::string& path) : d_(data), path_(path) {}
  template <class T>
  T pod() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, d_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  std::string str() {
    const auto n = pod<std::uint64_t>();
    need(n);
    std::string s = d_.substr(at_, n);
    at_ += n;
    return s;
  }
  template <class T = double>
  std::vector<T> vec() {
    const auto n = pod<std::uint64_t>();
    if (n > (d_.size() - at_) / sizeof(T)) fail();
    std::vector<T> v(n);
    if (n > 0) std::memcpy(v.data(), d_.data() + at_, n * sizeof(T));  // data() of an empty vector may be null
    at_ += n * sizeof(T);
    return v;
  }
  bool done() const { return at_ == d_.size(); }

 private:
  void need(std::size_t n) {
    if (n > d_.size() - at_) fail();
  }
  [[noreturn]] void fail() { throw std::runtime_error(path_ + ": checkpoint is truncated or corrupted"); }
  const std::string& d_;
  std::string path_;
  std::size_t at_ = 0;
};

}  // namespace

void save_checkpoint(const std::string& path, const Checkpoint& c) {
  Out o;
  o.pod(Checkpoint::kVersion);
  o.str(c.fingerprint);
  o.pod(c.step);
  o.pod(c.scale);
  o.pod(c.rate);
  for (double e : c.ref_edges) o.pod(e);
  o.str(c.rng_state);
  o.pod(c.frames_written);
  o.pod(c.last_frame_step);
  o.pod<std::uint64_t>(c.trace_since_frame.size());
  for (const auto& s : c.trace_since_frame) {
    o.pod(s.step);
    o.pod(s.time);
    o.pod<std::uint64_t>(s.values.size());
    for (const auto& [k, v] : s.values) {
      o.str(k);
      o.pod(v);
    }
  }
  o.pod(c.wall_seconds);
  o.pod(c.energy_max);
  o.pod(c.list_builds);
  for (const auto* v : {&c.x, &c.y, &c.z, &c.vx, &c.vy, &c.vz, &c.fx, &c.fy, &c.fz}) o.vec(*v);
  o.pod(c.dynamics_steps);
  const std::uint64_t sum = fnv1a(o.data());

  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error(fmt::format("{}: cannot write checkpoint", tmp));
    f.write(kMagic, sizeof kMagic);
    f.flush();
    test_point("checkpoint:writing");  // kill tests (formats/test_point.hpp): a half-written temporary
    f.write(o.data().data(), static_cast<std::streamsize>(o.data().size()));
    f.write(reinterpret_cast<const char*>(&sum), sizeof sum);
    f.flush();
    if (!f) throw std::runtime_error(fmt::format("{}: cannot write checkpoint (disk full?)", tmp));
  }
  test_point("checkpoint:written");
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error(fmt::format("{}: cannot rename checkpoint into place", path));
  test_point("checkpoint:renamed");
}

Checkpoint load_checkpoint(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(fmt::format("{}: no checkpoint to resume from", path));
  std::string all((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (all.size() < sizeof kMagic + 8 || std::memcmp(all.data(), kMagic, sizeof kMagic) != 0)
    throw std::runtime_error(fmt::format("{}: not a jamlines checkpoint", path));
  const std::string payload = all.substr(sizeof kMagic, all.size() - sizeof kMagic - 8);
  std::uint64_t sum = 0;
  std::memcpy(&sum, all.data() + all.size() - 8, 8);
  if (sum != fnv1a(payload)) throw std::runtime_error(fmt::format("{}: checkpoint is truncated or corrupted", path));
  In in(payload, path);
  Checkpoint c;
  const auto version = in.pod<std::uint32_t>();
  if (version != Checkpoint::kVersion)
    throw std::runtime_error(
        fmt::format("{}: checkpoint version {} is not the {} this build reads", path, version, Checkpoint::kVersion));
  c.fingerprint = in.str();
  c.step = in.pod<std::int64_t>();
  c.scale = in.pod<double>();
  c.rate = in.pod<double>();
  for (double& e : c.ref_edges) e = in.pod<double>();
  c.rng_state = in.str();
  c.frames_written = in.pod<std::uint64_t>();
  c.last_frame_step = in.pod<std::int64_t>();
  const auto ns = in.pod<std::uint64_t>();
  for (std::uint64_t k = 0; k < ns; ++k) {
    TraceSample s;
    s.step = in.pod<std::int64_t>();
    s.time = in.pod<double>();
    const auto nv = in.pod<std::uint64_t>();
    for (std::uint64_t m = 0; m < nv; ++m) {
      std::string key = in.str();
      s.values[key] = in.pod<double>();
    }
    c.trace_since_frame.push_back(std::move(s));
  }
  c.wall_seconds = in.pod<double>();
  c.energy_max = in.pod<double>();
  c.list_builds = in.pod<std::int64_t>();
  for (auto* v : {&c.x, &c.y, &c.z, &c.vx, &c.vy, &c.vz, &c.fx, &c.fy, &c.fz}) *v = in.vec();
  c.dynamics_steps = in.pod<std::int64_t>();
  if (!in.done()) throw std::runtime_error(fmt::format("{}: checkpoint has trailing data", path));
  return c;
}

void store_particles(const Particles& p, Checkpoint& c) {
  c.x = p.x, c.y = p.y, c.z = p.z;
  c.vx = p.vx, c.vy = p.vy, c.vz = p.vz;
  c.fx = p.fx, c.fy = p.fy, c.fz = p.fz;
}

void load_particles(const Checkpoint& c, Particles& p) {
  const std::size_t n = p.size();
  for (const auto* v : {&c.x, &c.y, &c.z, &c.vx, &c.vy, &c.vz, &c.fx, &c.fy, &c.fz})
    if (v->size() != n)
      throw std::runtime_error(fmt::format("checkpoint holds {} particles, the run has {}", v->size(), n));
  p.x = c.x, p.y = c.y, p.z = c.z;
  p.vx = c.vx, p.vy = c.vy, p.vz = c.vz;
  p.fx = c.fx, p.fy = c.fy, p.fz = c.fz;
}

}  // namespace jamlines::producer
