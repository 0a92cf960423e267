#include "analysis/h5_io.hpp"
#include "src/h5_diagnose.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <cstdlib>
#include <map>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace lfdem::analysis {

namespace {
struct Quiet {  // silence the HDF5 error stack printer; our messages name the problem
  H5E_auto2_t f = nullptr;
  void* d = nullptr;
  Quiet() { H5Eget_auto2(H5E_DEFAULT, &f, &d); H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
  ~Quiet() { H5Eset_auto2(H5E_DEFAULT, f, d); }
};
struct Id {
  hid_t id = -1;
  herr_t (*closer)(hid_t) = nullptr;
  Id(hid_t i, herr_t (*c)(hid_t)) : id(i), closer(c) {}
  ~Id() { if (id >= 0 && closer) closer(id); }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  operator hid_t() const { return id; }
};

bool path_exists(hid_t f, const std::string& path) {
  size_t pos = 1;
  while (true) {
    size_t nxt = path.find('/', pos);
    std::string pre = path.substr(0, nxt);
    if (H5Lexists(f, pre.c_str(), H5P_DEFAULT) <= 0) return false;
    if (nxt == std::string::npos) return true;
    pos = nxt + 1;
  }
}

std::vector<hsize_t> dims_of(hid_t f, const std::string& file, const std::string& path) {
  if (!path_exists(f, path)) throw std::runtime_error(file + ": missing dataset " + path);
  Id ds(H5Dopen2(f, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (ds < 0) throw std::runtime_error(file + ": cannot open dataset " + path);
  Id sp(H5Dget_space(ds), H5Sclose);
  int nd = H5Sget_simple_extent_ndims(sp);
  std::vector<hsize_t> d(nd > 0 ? nd : 0);
  if (nd > 0) H5Sget_simple_extent_dims(sp, d.data(), nullptr);
  return d;
}

template <class T>
hid_t native();
template <>
hid_t native<double>() { return H5T_NATIVE_DOUBLE; }
template <>
hid_t native<int>() { return H5T_NATIVE_INT; }
template <>
hid_t native<long long>() { return H5T_NATIVE_LLONG; }

template <class T>
std::vector<T> read_all(hid_t f, const std::string& file, const std::string& path, std::vector<hsize_t>* dout = nullptr) {
  auto d = dims_of(f, file, path);
  hsize_t n = 1;
  for (auto x : d) n *= x;
  std::vector<T> v(n);
  Id ds(H5Dopen2(f, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (n > 0 && H5Dread(ds, native<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    throw std::runtime_error(file + ": cannot read dataset " + path + " as a number array");
  if (dout) *dout = d;
  return v;
}

// rows [t, 0.., 0..] of a [T, ...] dataset
std::vector<double> read_frame_block(hid_t f, const std::string& file, const std::string& path, int t) {
  auto d = dims_of(f, file, path);
  if (d.empty()) throw std::runtime_error(file + ": " + path + " is a scalar");
  Id ds(H5Dopen2(f, path.c_str(), H5P_DEFAULT), H5Dclose);
  Id sp(H5Dget_space(ds), H5Sclose);
  std::vector<hsize_t> start(d.size(), 0), count = d;
  start[0] = (hsize_t)t;
  count[0] = 1;
  H5Sselect_hyperslab(sp, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  hsize_t n = 1;
  for (size_t k = 1; k < d.size(); ++k) n *= d[k];
  Id mem(H5Screate_simple(1, &n, nullptr), H5Sclose);
  std::vector<double> v(n);
  if (n > 0 && H5Dread(ds, H5T_NATIVE_DOUBLE, mem, sp, H5P_DEFAULT, v.data()) < 0)
    throw std::runtime_error(file + ": cannot read frame " + std::to_string(t) + " of " + path);
  return v;
}

bool read_int_attr(hid_t f, const std::string& obj, const char* name, long long& out) {
  if (!path_exists(f, obj)) return false;
  Id o(H5Oopen(f, obj.c_str(), H5P_DEFAULT), H5Oclose);
  if (o < 0 || H5Aexists(o, name) <= 0) return false;
  Id a(H5Aopen(o, name, H5P_DEFAULT), H5Aclose);
  Id sp(H5Aget_space(a), H5Sclose);
  hssize_t n = H5Sget_simple_extent_npoints(sp);
  if (n < 1) return false;
  std::vector<long long> v(n);
  if (H5Aread(a, H5T_NATIVE_LLONG, v.data()) < 0) return false;
  out = v[0];
  return true;
}
}  // namespace

struct TrajectoryReader::Impl {
  std::string file;
  hid_t f = -1;
  int T = 0, N = 0, dim = 3;
  std::vector<long long> step;
  std::vector<double> time, radius, edges, strain;
  std::vector<int> species;
  std::vector<long long> cstart, ccount;
  std::vector<int> pairs, state, image;
  std::vector<double> fn, ft;
  std::map<long long, double> rate_by_step;
  std::vector<long long> rate_steps;
  std::vector<double> rate_vals;
  ~Impl() { if (f >= 0) H5Fclose(f); }
};

TrajectoryReader::TrajectoryReader(const std::string& path) : p_(new Impl) {
  Quiet q;
  auto& P = *p_;
  P.file = path;
  if (!std::ifstream(path).good()) throw std::runtime_error(path + ": no such file (or not readable)");
  if (H5Fis_hdf5(path.c_str()) <= 0) throw std::runtime_error(path + ": not an HDF5 file");
  P.f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (P.f < 0) throw std::runtime_error(path + ": cannot open: " + lfdem::h5::open_failure_reason(path));
  const std::string base = "/particles/all/";
  auto dpos = dims_of(P.f, path, base + "position/value");
  if (dpos.size() != 3 || dpos[2] != 3)
    throw std::runtime_error(path + ": " + base + "position/value must be [T,N,3]");
  P.T = (int)dpos[0];
  P.N = (int)dpos[1];
  // A run killed between records may leave per-frame datasets of different lengths: use the
  // frames present in all of them.
  for (const char* q2 : {"velocity/value", "angular_velocity/value"}) {
    auto d = dims_of(P.f, path, base + q2);
    if (d.size() != 3 || d[1] != dpos[1] || d[2] != 3)
      throw std::runtime_error(path + ": " + base + q2 + " must be [T,N,3] with the N of position/value");
    P.T = std::min(P.T, (int)d[0]);
  }
  P.step = read_all<long long>(P.f, path, base + "position/step");
  P.time = read_all<double>(P.f, path, base + "position/time");
  P.T = std::min(P.T, (int)P.step.size());
  P.radius = read_all<double>(P.f, path, base + "radius");
  if ((int)P.radius.size() != P.N) throw std::runtime_error(path + ": radius length != N");
  if (path_exists(P.f, base + "species")) P.species = read_all<int>(P.f, path, base + "species");
  std::vector<hsize_t> de;
  P.edges = read_all<double>(P.f, path, base + "box/edges/value", &de);
  if (de.size() != 3 || de[1] != 3 || de[2] != 3)
    throw std::runtime_error(path + ": " + base + "box/edges/value must be [T,3,3]");
  P.T = std::min(P.T, (int)de[0]);
  long long dim = 0;
  if (read_int_attr(P.f, "/parameters", "dim", dim)) P.dim = (int)dim;
  else P.dim = (P.edges.size() >= 9 && P.edges[4] == 0) ? 2 : 3;  // ly == 0 -> monolayer
  if (P.dim != 2 && P.dim != 3) throw std::runtime_error(path + ": /parameters@dim must be 2 or 3");
  // contacts
  if (!path_exists(P.f, "/contacts")) throw std::runtime_error(path + ": missing group /contacts (contact network)");
  P.strain = read_all<double>(P.f, path, "/contacts/strain");
  P.cstart = read_all<long long>(P.f, path, "/contacts/start");
  P.ccount = read_all<long long>(P.f, path, "/contacts/count");
  P.T = std::min({P.T, (int)P.strain.size(), (int)P.cstart.size(), (int)P.ccount.size()});
  std::vector<hsize_t> dp;
  P.pairs = read_all<int>(P.f, path, "/contacts/pairs", &dp);
  const long long K = dp.empty() ? 0 : (long long)dp[0];
  if (K > 0 && (dp.size() != 2 || dp[1] != 2)) throw std::runtime_error(path + ": /contacts/pairs must be [K,2]");
  P.state = read_all<int>(P.f, path, "/contacts/state");
  if ((long long)P.state.size() != K) throw std::runtime_error(path + ": /contacts/state length != K");
  if (path_exists(P.f, "/contacts/image")) {
    P.image = read_all<int>(P.f, path, "/contacts/image");
    if ((long long)P.image.size() != 3 * K) throw std::runtime_error(path + ": /contacts/image must be [K,3]");
  }
  if (path_exists(P.f, "/contacts/normal_force")) P.fn = read_all<double>(P.f, path, "/contacts/normal_force");
  if (path_exists(P.f, "/contacts/tangential_force")) P.ft = read_all<double>(P.f, path, "/contacts/tangential_force");
  // A damaged file (a full disk, a crash): use the readable prefix, with a warning. The
  // writer marks how many frames were written completely (/parameters@frames_complete).
  std::string damage;
  long long fc = -1;
  if (read_int_attr(P.f, "/parameters", "frames_complete", fc) && fc >= 0 && fc < P.T) {
    damage = std::to_string(P.T - fc) + " frame(s) not completely written";
    P.T = (int)fc;
  }
  for (int t = 0; t < P.T; ++t)
    if (P.cstart[t] < 0 || P.ccount[t] < 0 || P.cstart[t] + P.ccount[t] > K) {
      if (t == 0)
        throw std::runtime_error(path + ": /contacts/start/count of frame 0 out of range");
      damage += std::string(damage.empty() ? "" : "; ") + "contact rows of frame " + std::to_string(t) +
                " and later missing";
      P.T = t;
      break;
    }
  for (int tries = 0; P.T > 0 && tries < 4; ++tries) {
    try {
      (void)read_frame_block(P.f, path, base + "position/value", P.T - 1);
      break;
    } catch (const std::exception&) {
      --P.T;
      damage += std::string(damage.empty() ? "" : "; ") + "frame " + std::to_string(P.T) + " unreadable";
    }
  }
  if (!damage.empty())
    std::fprintf(stderr, "warning: %s: damaged trajectory (%s); using its first %d frames\n", path.c_str(),
                 damage.c_str(), P.T);
  for (long long k = 0; k < 2 * K; ++k)
    if (P.pairs[k] < 0 || P.pairs[k] >= P.N) throw std::runtime_error(path + ": /contacts/pairs index out of range");
  // shear rate of each frame
  if (path_exists(P.f, "/observables/shear_rate/value")) {
    P.rate_vals = read_all<double>(P.f, path, "/observables/shear_rate/value");
    P.rate_steps = read_all<long long>(P.f, path, "/observables/shear_rate/step");
    if (P.rate_steps.size() != P.rate_vals.size()) throw std::runtime_error(path + ": /observables/shear_rate step/value lengths differ");
    for (size_t k = 0; k < P.rate_vals.size(); ++k) P.rate_by_step[P.rate_steps[k]] = P.rate_vals[k];
  } else {
    throw std::runtime_error(path + ": missing /observables/shear_rate (needed for non-affine velocities)");
  }
}

TrajectoryReader::~TrajectoryReader() = default;
int TrajectoryReader::n_frames() const { return p_->T; }
int TrajectoryReader::N() const { return p_->N; }
int TrajectoryReader::dim() const { return p_->dim; }
double TrajectoryReader::strain(int t) const { return p_->strain.at(t); }

HostFrame TrajectoryReader::frame(int t) const {
  Quiet q;
  const auto& P = *p_;
  if (t < 0 || t >= P.T) throw std::out_of_range("frame index out of range");
  HostFrame f;
  f.dim = P.dim;
  f.N = P.N;
  const double* e = &P.edges[9 * (size_t)t];
  f.lx = e[0];
  f.ly = P.dim == 2 ? 0.0 : e[4];  // 2D files store a nominal y edge (2 a_max) for viewers
  f.lz = e[8];
  f.shear_disp = e[6];
  f.strain = P.strain[t];
  f.time = P.time.size() > (size_t)t ? P.time[t] : 0;
  f.step = (long)P.step[t];
  const std::string base = "/particles/all/";
  f.pos = read_frame_block(P.f, P.file, base + "position/value", t);
  f.vel = read_frame_block(P.f, P.file, base + "velocity/value", t);
  f.omega = read_frame_block(P.f, P.file, base + "angular_velocity/value", t);
  f.radius = P.radius;
  f.species = P.species;
  auto it = P.rate_by_step.find(P.step[t]);
  if (it != P.rate_by_step.end()) {
    f.shear_rate = it->second;
  } else if (!P.rate_steps.empty()) {
    // nearest recorded step
    size_t best = 0;
    for (size_t k = 1; k < P.rate_steps.size(); ++k)
      if (std::llabs(P.rate_steps[k] - P.step[t]) < std::llabs(P.rate_steps[best] - P.step[t])) best = k;
    f.shear_rate = P.rate_vals[best];
  }
  const long long s = P.cstart[t], c = P.ccount[t];
  f.c_p0.resize(c);
  f.c_p1.resize(c);
  f.c_state.resize(c);
  for (long long k = 0; k < c; ++k) {
    f.c_p0[k] = P.pairs[2 * (s + k)];
    f.c_p1[k] = P.pairs[2 * (s + k) + 1];
    f.c_state[k] = P.state[s + k];
  }
  if (!P.image.empty()) f.c_image.assign(P.image.begin() + 3 * s, P.image.begin() + 3 * (s + c));
  if (P.fn.size() == P.state.size()) f.c_fn.assign(P.fn.begin() + s, P.fn.begin() + s + c);
  if (P.ft.size() == 3 * P.state.size()) f.c_ft.assign(P.ft.begin() + 3 * s, P.ft.begin() + 3 * (s + c));
  return f;
}

// ---------------------------------------------------------------- writer
namespace {
void put(hid_t loc, const std::string& name, const std::vector<double>& v, std::vector<hsize_t> dims = {}) {
  if (dims.empty()) dims = {(hsize_t)v.size()};
  Id sp(H5Screate_simple((int)dims.size(), dims.data(), nullptr), H5Sclose);
  Id ds(H5Dcreate2(loc, name.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  if (ds < 0) throw std::runtime_error("cannot create dataset " + name);
  if (!v.empty()) H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
}
void put_i(hid_t loc, const std::string& name, const std::vector<long long>& v) {
  hsize_t n = v.size();
  Id sp(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Id ds(H5Dcreate2(loc, name.c_str(), H5T_NATIVE_LLONG, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  if (ds < 0) throw std::runtime_error("cannot create dataset " + name);
  if (n) H5Dwrite(ds, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
}
void attr(hid_t loc, const std::string& name, double v) {
  Id sp(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(H5Acreate2(loc, name.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
}
void attr_s(hid_t loc, const std::string& name, const std::string& v) {
  Id t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t, v.size() + 1);
  Id sp(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(H5Acreate2(loc, name.c_str(), t, sp, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  H5Awrite(a, t, v.c_str());
}
Id group(hid_t loc, const std::string& name) { return Id(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose); }
}  // namespace

double trajectory_window_start(const std::string& traj, double fallback) {
  Quiet q;
  hid_t f = H5Fopen(traj.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return fallback;
  std::string text;
  hid_t g = H5Oopen(f, "/parameters", H5P_DEFAULT);
  if (g >= 0) {
    if (H5Aexists(g, "scene_toml") > 0) {
      hid_t a = H5Aopen(g, "scene_toml", H5P_DEFAULT);
      hid_t t = H5Aget_type(a);
      if (H5Tis_variable_str(t) > 0) {
        char* s = nullptr;  // read with the file's own type (its character set)
        if (H5Aread(a, t, &s) >= 0 && s) { text = s; H5free_memory(s); }
      } else {
        size_t n = H5Tget_size(t);
        std::string buf(n, '\0');
        if (H5Aread(a, t, &buf[0]) >= 0) text = buf.c_str();
      }
      H5Tclose(t);
      H5Aclose(a);
    }
    H5Oclose(g);
  }
  H5Fclose(f);
  // the resolved scene: "[run]" section, line "sample_from = X"
  std::istringstream in(text);
  std::string line, sec;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '[') sec = line;
    else if (sec.rfind("[run]", 0) == 0 && line.rfind("sample_from", 0) == 0) {
      auto eq = line.find('=');
      if (eq != std::string::npos) {
        char* e = nullptr;
        double v = std::strtod(line.c_str() + eq + 1, &e);
        if (e != line.c_str() + eq + 1 && std::isfinite(v) && v >= 0) return v;
      }
    }
  }
  return fallback;
}

void write_analysis_h5(const std::string& path, const TrajectoryAnalysis& ta, const std::string& source) {
  Quiet q;
  Id f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  if (f < 0) throw std::runtime_error(path + ": cannot create output file");
  const auto& fr = ta.frames();
  const auto s = ta.summary();
  const auto& o = ta.options();
  attr_s(f, "source", source);
  attr_s(f, "creator", "lfdem analyze");
  attr(f, "from_strain", o.from_strain);
  {
    Id g = group(f, "/frames");
    auto col = [&](const std::string& n, auto get) {
      std::vector<double> v;
      for (const auto& x : fr) v.push_back((double)get(x));
      put(g, n, v);
    };
    col("strain", [](const FrameResult& x) { return x.strain; });
    col("step", [](const FrameResult& x) { return (double)x.step; });
    col("shear_rate", [](const FrameResult& x) { return x.shear_rate; });
    col("Z", [](const FrameResult& x) { return x.Z; });
    col("Z_net", [](const FrameResult& x) { return x.Z_net; });
    col("sliding_fraction", [](const FrameResult& x) { return x.sliding_fraction; });
    col("n_frictional", [](const FrameResult& x) { return x.n_frictional; });
    col("omega_std", [](const FrameResult& x) { return x.omega_std; });
    col("omega_kurtosis", [](const FrameResult& x) { return x.omega_kurtosis; });
    if (s.rigidity) {
      col("rank", [](const FrameResult& x) { return x.rank; });
      col("redundant", [](const FrameResult& x) { return x.redundant; });
      col("dof", [](const FrameResult& x) { return x.dof; });
      col("n_clusters", [](const FrameResult& x) { return x.n_clusters; });
      col("largest_cluster", [](const FrameResult& x) { return x.largest_cluster; });
      col("n_overcon_contacts", [](const FrameResult& x) { return x.n_overcon_contacts; });
      col("n_wrapping_clusters", [](const FrameResult& x) { return x.n_wrapping_clusters; });
      for (int qq = 0; qq < 4; ++qq)
        col(std::string("m_rig_") + reading_name((RigidReading)qq), [qq](const FrameResult& x) { return x.m_rig[qq]; });
      // per-frame, per-particle rigid cluster labels [frames, N] (-1 = not in a cluster)
      if (!fr.empty()) {
        hsize_t dims[2] = {(hsize_t)fr.size(), (hsize_t)fr.front().N};
        std::vector<int> lab;
        lab.reserve(dims[0] * dims[1]);
        for (const auto& x : fr) {
          for (int i = 0; i < (int)dims[1]; ++i)
            lab.push_back(i < (int)x.rigid_label.size() ? x.rigid_label[i] : -1);
        }
        Id sp(H5Screate_simple(2, dims, nullptr), H5Sclose);
        Id ds(H5Dcreate2(g, "rigid_label", H5T_NATIVE_INT, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
        if (ds < 0) throw std::runtime_error("cannot create dataset rigid_label");
        if (!lab.empty()) H5Dwrite(ds, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, lab.data());
      }
    }
    for (size_t k = 0; k < s.ks.size(); ++k) {
      Id gk = group(g, "k" + std::to_string(s.ks[k]));
      auto kc = [&](const std::string& n, auto get) {
        std::vector<double> v;
        for (const auto& x : fr) v.push_back(k < x.kres.size() ? (double)get(x.kres[k]) : NAN);
        put(gk, n, v);
      };
      kc("n_kparticles", [](const KFrame& x) { return x.n_kparticles; });
      kc("n_kclusters", [](const KFrame& x) { return x.n_kclusters; });
      kc("largest", [](const KFrame& x) { return x.largest; });
      kc("percolating", [](const KFrame& x) { return x.percolating; });
      kc("extent_spanning", [](const KFrame& x) { return x.extent_spanning; });
      kc("percolating_x", [](const KFrame& x) { return x.perc_dir[0]; });
      if (s.dim == 3) kc("percolating_y", [](const KFrame& x) { return x.perc_dir[1]; });
      kc("percolating_z", [&](const KFrame& x) { return x.perc_dir[s.dim == 3 ? 2 : 1]; });
    }
  }
  {
    Id g = group(f, "/summary");
    attr(g, "n_frames", s.n_frames);
    attr(g, "N", s.N);
    attr(g, "dim", s.dim);
    attr(g, "Z", s.Z);
    attr(g, "Z_net", s.Z_net);
    attr(g, "sliding_fraction", s.sliding_fraction);
    if (s.rigidity) {
      for (int qq = 0; qq < 4; ++qq) {
        std::string n = reading_name((RigidReading)qq);
        attr(g, "m_rig_" + n, s.m_rig[qq]);
        attr(g, "m_rig_std_" + n, s.m_rig_std[qq]);
        attr(g, "chi_rig_" + n, s.chi_rig[qq]);
      }
      attr(g, "m_rig", s.m_rig[(int)kDefaultReading]);
      attr(g, "chi_rig", s.chi_rig[(int)kDefaultReading]);
      attr_s(g, "m_rig_reading", reading_name(kDefaultReading));
      attr(g, "N_C", s.N_C);
      attr(g, "largest_cluster", s.largest_cluster);
    }
    for (size_t k = 0; k < s.ks.size(); ++k) {
      std::string kk = "k" + std::to_string(s.ks[k]);
      attr(g, "f_perc_" + kk, s.f_perc[k]);
      attr(g, "f_extent_" + kk, s.f_extent[k]);
      attr(g, "f_perc_x_" + kk, s.f_perc_dir[k][0]);
      if (s.dim == 3) attr(g, "f_perc_y_" + kk, s.f_perc_dir[k][1]);
      attr(g, "f_perc_z_" + kk, s.f_perc_dir[k][s.dim == 3 ? 2 : 1]);
    }
    attr(g, "r0_vx", s.r0_vx);
    attr(g, "r0_vz", s.r0_vz);
    attr(g, "C_omega_near", s.C_omega_near);
    attr(g, "omega_std", s.omega_std);
    attr(g, "omega_kurtosis", s.omega_kurtosis);
    attr(g, "omega_prime_std", s.omega_prime_std);
  }
  if (s.rigidity) {
    Id g = group(f, "/clusters");
    std::vector<long long> sz, cnt;
    for (const auto& [a, b] : s.cluster_size_hist) { sz.push_back(a); cnt.push_back(b); }
    put_i(g, "size", sz);
    put_i(g, "count", cnt);
    put(g, "Omega_nonaffine", s.Omega_nonaffine);
    put(g, "Omega_lab", s.Omega_lab);
    std::vector<double> osz, ofr, owr;
    for (size_t t = 0; t < fr.size(); ++t)
      for (size_t c = 0; c < fr[t].Omega_size.size(); ++c) {
        osz.push_back(fr[t].Omega_size[c]);
        ofr.push_back((double)t);
        owr.push_back(fr[t].Omega_wrap[c]);
      }
    put(g, "Omega_cluster_size", osz);
    put(g, "Omega_frame", ofr);
    put(g, "Omega_wrap_rank", owr);
  }
  const auto& acc = ta.motion();
  if (acc.init) {
    Id g = group(f, "/correlations");
    attr(g, "a_s", acc.a_s);
    put(g, "r", acc.Cvx.centres());
    put(g, "C_vx", acc.Cvx.C());
    put(g, "C_vz", acc.Cvz.C());
    if (s.dim == 3) put(g, "C_vy", acc.Cvy.C());
    put(g, "C_omega", acc.Cw.C());
    put(g, "pair_count", acc.Cvx.count);
    attr(g, "r0_vx", s.r0_vx);
    attr(g, "r0_vz", s.r0_vz);
    attr(g, "C_omega_near", s.C_omega_near);
    Id gt = group(g, "omega_r_theta");
    attr(gt, "dr", acc.rt_dr);
    attr(gt, "ntheta", acc.nt);
    {
      std::vector<double> re(acc.nr + 1), te(acc.nt + 1);
      for (int k = 0; k <= acc.nr; ++k) re[k] = k * acc.rt_dr;
      for (int k = 0; k <= acc.nt; ++k) te[k] = -M_PI + k * 2 * M_PI / acc.nt;
      put(gt, "r_edges", re);
      put(gt, "theta_edges", te);
    }
    const char* pn[3] = {"all", "inside_inside", "inside_outside"};
    for (int p = 0; p < 3; ++p) {
      std::vector<double> c(acc.rt_sum[p].size(), NAN);
      for (size_t k = 0; k < c.size(); ++k)
        if (acc.rt_cnt[p][k] > 0) c[k] = acc.rt_sum[p][k] / acc.rt_cnt[p][k];
      put(gt, pn[p], c, {(hsize_t)acc.nr, (hsize_t)acc.nt});
      put(gt, std::string(pn[p]) + "_count", acc.rt_cnt[p], {(hsize_t)acc.nr, (hsize_t)acc.nt});
    }
    Id gp = group(f, "/pdf");
    put(gp, "omega_prime", acc.pdf_all.centres());
    put(gp, "all", acc.pdf_all.pdf());
    put(gp, "all_err", acc.pdf_all.err());
    put(gp, "all_err_frames", acc.pdf_all.err_frames());
    for (size_t p = 0; p < acc.pop_names.size(); ++p) {
      const auto& n = acc.pop_names[p];
      put(gp, "inside_" + n, acc.pdf_in[p].pdf());
      put(gp, "inside_" + n + "_err", acc.pdf_in[p].err());
      put(gp, "inside_" + n + "_err_frames", acc.pdf_in[p].err_frames());
      put(gp, "outside_" + n + "_err_frames", acc.pdf_out[p].err_frames());
      put(gp, "outside_" + n, acc.pdf_out[p].pdf());
      put(gp, "outside_" + n + "_err", acc.pdf_out[p].err());
      attr(gp, "std_inside_" + n, acc.mom_in[p].stddev());
      attr(gp, "std_outside_" + n, acc.mom_out[p].stddev());
      attr(gp, "n_inside_" + n, acc.mom_in[p].n);
      attr(gp, "n_outside_" + n, acc.mom_out[p].n);
    }
  }
}

}  // namespace lfdem::analysis
