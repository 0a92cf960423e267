// Atomic HDF5 checkpoints of a run (see checkpoint.hpp for the layout).
#include "src/checkpoint.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <vector>
#include <stdexcept>

#include "src/core/errors.hpp"
#include "src/io/file_guard.hpp"
#include "src/io/h5_diagnose.hpp"
#include "src/io/h5md.hpp"

namespace lfdem {

namespace {

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '/') o += "%2F";
    else if (c == '%') o += "%25";
    else o += c;
  }
  if (o.empty()) throw std::invalid_argument("checkpoint: an array without a name");
  if (o == ".") o = "%2E";
  return o;
}

std::string unescape(const std::string& s) {
  std::string o;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size()) {
      std::string h = s.substr(i + 1, 2);
      if (h == "2F") { o += '/'; i += 2; continue; }
      if (h == "25") { o += '%'; i += 2; continue; }
      if (h == "2E") { o += '.'; i += 2; continue; }
    }
    o += s[i];
  }
  return o;
}

std::vector<std::string> children(hid_t g) {
  std::vector<std::string> names;
  H5G_info_t info;
  if (H5Gget_info(g, &info) < 0) throw std::runtime_error("cannot list group");
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    ssize_t n = H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (n < 0) throw std::runtime_error("cannot read a link name");
    std::string s((size_t)n, '\0');
    H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, &s[0], (size_t)n + 1, H5P_DEFAULT);
    names.push_back(s);
  }
  return names;
}

h5::Id group(hid_t loc, const char* name) {
  hid_t g = H5Gcreate2(loc, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (g < 0) throw std::runtime_error(std::string("cannot create group ") + name);
  return h5::Id(g);
}

void fsync_path(const std::string& p, bool dir) {
  int fd = ::open(p.c_str(), dir ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd >= 0) { ::fsync(fd); ::close(fd); }
}

// digest helpers: every value with its name and length, so that moved bytes change it
void dg(std::uint64_t& h, const std::string& s) {
  const std::uint64_t n = s.size();
  h = fnv1a(&n, sizeof n, h);
  h = fnv1a(s, h);
}
template <class T>
void dg(std::uint64_t& h, const std::vector<T>& v) {
  const std::uint64_t n = v.size();
  h = fnv1a(&n, sizeof n, h);
  if (n) h = fnv1a(v.data(), v.size() * sizeof(T), h);
}
void dgd(std::uint64_t& h, double x) { h = fnv1a(&x, sizeof x, h); }
void dgi(std::uint64_t& h, long long x) { h = fnv1a(&x, sizeof x, h); }

std::string num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

}  // namespace

// Values a Simulation must never see: checked after the checksum (which catches flipped bits
// but not a checkpoint written from a bad state, or one without a checksum).
void validate_checkpoint(const Checkpoint& c, const std::string& path) {
  const std::string bad = path + ": invalid checkpoint: ";
  const InitialConfig& k = c.config;
  // the configuration (radii, species, positions near the box) by the one configuration check:
  // version 3 the state's own, 1-2 the /config copy; the state's structure (sizes, perm) by
  // restart_configuration
  validate_config(k, path + (c.format_version >= 3 ? " /state" : " /config"));
  try {
    (void)restart_configuration(c.state);
  } catch (const InputError& e) {
    throw InputError(bad + e.what());
  }
  if (!std::isfinite(c.strain) || c.strain < 0)
    throw InputError(bad + "/checkpoint@strain = " + num(c.strain) + " (must be finite and >= 0)");
  if (c.step < 0) throw InputError(bad + "/checkpoint@step = " + std::to_string(c.step) + " < 0");
  const size_t n = k.radius.size();
  auto reals = [&](const char* name) -> const std::vector<double>* {
    auto it = c.state.reals.find(name);
    return it == c.state.reals.end() ? nullptr : &it->second;
  };
  auto ints = [&](const char* name) -> const std::vector<long long>* {
    auto it = c.state.ints.find(name);
    return it == c.state.ints.end() ? nullptr : &it->second;
  };
  for (auto& [name, v] : c.state.reals) {
    static const char* finite_ones[] = {"pos", "vel", "omega", "box", "clock", "contact_ut",
                                        "contact_ur", "cg_warm_start", "u_nonaffine"};
    bool must = false;
    for (auto f : finite_ones) must = must || name == f;
    if (!must) continue;  // e.g. observables: a transient jam may hold an infinite viscosity
    for (size_t i = 0; i < v.size(); ++i)
      if (!std::isfinite(v[i]))
        throw InputError(bad + "/state/reals/" + escape(name) + "[" + std::to_string(i) + "] = " +
                         num(v[i]) + " is not finite");
  }
  for (auto& [name, v] : c.run_reals)
    if (!std::isfinite(v))
      throw InputError(bad + "/run/reals/" + escape(name) + " = " + num(v) + " is not finite");
  for (auto& [name, v] : c.run_ints)
    if (v < 0) throw InputError(bad + "/run/ints/" + escape(name) + " = " + std::to_string(v) + " < 0");
  if (auto* N = ints("N"))
    if (N->size() != 1 || (*N)[0] != (long long)n)
      throw InputError(bad + "/state/ints/N does not match the " + std::to_string(n) +
                       " particles of /config");
  if (auto* d = ints("dim"))
    if (d->size() != 1 || (*d)[0] != k.dim)
      throw InputError(bad + "/state/ints/dim does not match /config@dim");
  double L[3] = {k.lx, k.ly, k.lz};
  if (auto* b = reals("box")) {
    if (b->size() != 4) throw InputError(bad + "/state/reals/box must hold 4 values");
    for (int a = 0; a < 3; ++a) {
      if (a == 1 && k.dim == 2) continue;
      if (!((*b)[a] > 0))
        throw InputError(bad + "/state/reals/box[" + std::to_string(a) + "] = " + num((*b)[a]) +
                         " (box lengths must be > 0)");
      L[a] = (*b)[a];
    }
    if ((*b)[3] < 0 || (*b)[3] > (*b)[0])
      throw InputError(bad + "/state/reals/box[3] (shear offset) = " + num((*b)[3]) +
                       " is not in [0, lx]");
  }
  for (const char* name : {"pos", "vel", "omega"})
    if (auto* v = reals(name))
      if (v->size() != 3 * n)
        throw InputError(bad + "/state/reals/" + name + " holds " + std::to_string(v->size()) +
                         " values, not 3 N = " + std::to_string(3 * n));
  if (auto* v = reals("pos")) {
    // a valid run keeps z in [0, lz] and x, y within a few box lengths of the cell
    for (size_t i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a) {
        if (a == 1 && k.dim == 2) continue;
        const double q = (*v)[3 * i + a];
        const double lo = a == 2 ? -1e-9 * L[2] : -4 * L[a], hi = a == 2 ? L[2] * (1 + 1e-9) : 5 * L[a];
        if (!(q >= lo && q <= hi))
          throw InputError(bad + "/state/reals/pos: particle " + std::to_string(i) + " coordinate " +
                           std::to_string(a) + " = " + num(q) + " is outside the box (length " +
                           num(L[a]) + ")");
      }
  }
  if (auto* cl = reals("clock")) {
    if (cl->size() != 7) throw InputError(bad + "/state/reals/clock must hold 7 values");
    if ((*cl)[0] < 0 || (*cl)[1] < 0 || (*cl)[2] < 0)
      throw InputError(bad + "/state/reals/clock: negative strain, time or dt");
  }
  if (auto* st = ints("step"))
    if (st->size() != 1 || (*st)[0] < 0) throw InputError(bad + "/state/ints/step is not a count >= 0");
  const auto* cp = ints("contact_pairs");
  const auto* cs = ints("contact_state");
  if (cp || cs) {
    if (!cp || !cs || cp->size() != 2 * cs->size())
      throw InputError(bad + "/state/ints/contact_pairs must hold 2 entries per contact_state entry");
    for (size_t q = 0; q < cs->size(); ++q) {
      const long long a = (*cp)[2 * q], b = (*cp)[2 * q + 1];
      if (a < 0 || b < 0 || a >= (long long)n || b >= (long long)n || a == b)
        throw InputError(bad + "/state/ints/contact_pairs: contact " + std::to_string(q) + " = (" +
                         std::to_string(a) + ", " + std::to_string(b) +
                         ") is not a pair of distinct particles in [0, " + std::to_string(n) + ")");
      if ((*cs)[q] < 0 || (*cs)[q] > 3)
        throw InputError(bad + "/state/ints/contact_state[" + std::to_string(q) + "] = " +
                         std::to_string((*cs)[q]) + " is not a contact state (0..3)");
    }
  }
}

std::uint64_t checkpoint_digest(const Checkpoint& c) {
  std::uint64_t h = kFnvOffset;
  const bool v2 = c.format_version < 3;  // the configuration copy of versions 1-2 is checksummed
  dg(h, std::string(v2 ? "lfdem-checkpoint-2" : "lfdem-checkpoint-3"));
  dg(h, c.program_version);
  dg(h, c.scene_toml);
  dg(h, c.trajectory);
  dg(h, c.run_id);
  dg(h, c.scene_hash);
  dgd(h, c.strain);
  dgi(h, c.step);
  for (auto& [k, v] : c.state.reals) { dg(h, k); dg(h, v); }
  for (auto& [k, v] : c.state.ints) { dg(h, k); dg(h, v); }
  for (auto& [k, v] : c.run_reals) { dg(h, k); dgd(h, v); }
  for (auto& [k, v] : c.run_ints) { dg(h, k); dgi(h, v); }
  if (!v2) return h;
  dgi(h, c.config.dim);
  dgd(h, c.config.lx);
  dgd(h, c.config.ly);
  dgd(h, c.config.lz);
  dgd(h, c.config.shear_disp);
  dgd(h, c.config.strain);
  dg(h, c.config.pos);
  dg(h, c.config.radius);
  dg(h, std::vector<long long>(c.config.species.begin(), c.config.species.end()));
  return h;
}

// Whole-file checksum in a 512-byte HDF5 user block: "LFDEM-CKPT FNV1A64 <hex>\n" over every
// byte after the block. Verified before HDF5 parses anything, so a damaged file never reaches
// HDF5's own readers (a damaged variable-length string can crash them).
constexpr std::size_t kUserBlock = 512;
const char kFileSig[] = "LFDEM-CKPT FNV1A64 ";

std::uint64_t file_digest(const std::string& path, std::size_t from) {
  std::ifstream f(path, std::ios::binary);
  f.seekg((std::streamoff)from);
  std::uint64_t h = kFnvOffset;
  std::vector<char> buf(1 << 16);
  while (f) {
    f.read(buf.data(), (std::streamsize)buf.size());
    std::streamsize n = f.gcount();
    if (n <= 0) break;
    h = fnv1a(buf.data(), (std::size_t)n, h);
  }
  return h;
}

void seal_file(const std::string& path) {
  std::string head = std::string(kFileSig) + hex64(file_digest(path, kUserBlock)) + "\n";
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(0);
  f.write(head.data(), (std::streamsize)head.size());
  f.flush();
  if (!f) throw std::runtime_error("cannot write the checksum block of " + path);
}

// Throws InputError for a file whose checksum block does not match; returns without a check
// for checkpoints written before the block existed (they start with the HDF5 signature) and
// files without the block.
void verify_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char head[64] = {0};
  f.read(head, sizeof head);
  if (f.gcount() >= 8 && std::memcmp(head, "\x89HDF\r\n\x1a\n", 8) == 0) return;  // older format
  const std::size_t ns = sizeof kFileSig - 1;
  // no block of ours (not HDF5 at all, or the block itself damaged): HDF5's own check and the
  // payload checksum decide
  if ((std::size_t)f.gcount() < ns + 16 || std::memcmp(head, kFileSig, ns) != 0) return;
  std::string stored(head + ns, 16);
  if (stored != hex64(file_digest(path, kUserBlock)))
    throw InputError(path + ": checkpoint is corrupt: its file checksum does not match its contents "
                     "(damaged after it was written); use an earlier checkpoint or start the run again");
}

void write_checkpoint(const std::string& path, const Checkpoint& c) {
  h5::quiet_errors();
  const std::string tmp = path + ".tmp." + std::to_string((long)::getpid());
  try {
    {
      h5::Id fcpl(H5Pcreate(H5P_FILE_CREATE));
      H5Pset_userblock(fcpl, kUserBlock);
      hid_t f = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT);
      if (f < 0) throw InputError(tmp + ": cannot create the checkpoint file: " + h5::last_error("create"));
      h5::Id file(f);
      h5::Id g = group(file, "checkpoint");
      h5::write_string_attr(g, "format", "lfdem-checkpoint");
      h5::write_int_attr(g, "format_version", {3});
      h5::write_string_attr(g, "program_version", c.program_version);
      h5::write_string_attr(g, "scene_toml", c.scene_toml);
      h5::write_string_attr(g, "trajectory", c.trajectory);
      h5::write_double_attr(g, "strain", c.strain);
      h5::write_string_attr(g, "run_id", c.run_id);
      h5::write_string_attr(g, "scene_hash", c.scene_hash);
      {
        Checkpoint v3 = c;  // the digest of what is written: version 3
        v3.format_version = 3;
        h5::write_string_attr(g, "checksum", hex64(checkpoint_digest(v3)));
      }
      {
        hsize_t one = 1;
        h5::Id sp(H5Screate_simple(1, &one, nullptr));
        h5::Id a(H5Acreate2(g, "step", H5T_STD_I64LE, sp, H5P_DEFAULT, H5P_DEFAULT));
        long long s = c.step;
        H5Awrite(a, H5T_NATIVE_LLONG, &s);
      }
      h5::Id st = group(file, "state");
      h5::Id sr = group(st, "reals"), si = group(st, "ints");
      for (auto& [k, v] : c.state.reals) h5::write_vector(sr, escape(k), v);
      for (auto& [k, v] : c.state.ints) h5::write_vector(si, escape(k), v);
      h5::Id rn = group(file, "run");
      h5::Id rr = group(rn, "reals"), ri = group(rn, "ints");
      for (auto& [k, v] : c.run_reals) h5::write_vector(rr, escape(k), std::vector<double>{v});
      for (auto& [k, v] : c.run_ints) h5::write_vector(ri, escape(k), std::vector<long long>{v});
      if (H5Fflush(file, H5F_SCOPE_GLOBAL) < 0) throw std::runtime_error(h5::last_error("flush"));
    }
    seal_file(tmp);
    fsync_path(tmp, false);
    if (std::rename(tmp.c_str(), path.c_str()) != 0)
      throw InputError(path + ": cannot move the new checkpoint into place");
    auto slash = path.find_last_of('/');
    fsync_path(slash == std::string::npos ? "." : path.substr(0, slash == 0 ? 1 : slash), true);
  } catch (const InputError&) {
    std::remove(tmp.c_str());
    throw;
  } catch (const std::exception& e) {
    std::remove(tmp.c_str());
    throw InputError(path + ": writing the checkpoint failed: " + e.what());
  }
}

Checkpoint read_checkpoint(const std::string& path) {
  h5::quiet_errors();
  struct stat sb;
  if (::stat(path.c_str(), &sb) != 0) throw InputError(path + ": no such checkpoint file");
  verify_file(path);
  if (H5Fis_hdf5(path.c_str()) <= 0) throw InputError(path + ": not an HDF5 file");
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw InputError(path + ": HDF5 file cannot be opened: " + h5::open_failure_reason(path));
  h5::Id file(f);
  const std::string bad = path + ": not an lfdem checkpoint: ";
  Checkpoint c;
  try {
    for (auto p : {"/checkpoint", "/state/reals", "/state/ints", "/run/reals", "/run/ints"})
      if (!h5::exists(file, p)) throw InputError(bad + "missing group " + p);
    h5::Id g(H5Gopen2(file, "/checkpoint", H5P_DEFAULT));
    if (h5::read_string_attr(g, "format") != "lfdem-checkpoint")
      throw InputError(bad + "/checkpoint@format is not \"lfdem-checkpoint\"");
    c.program_version = h5::read_string_attr(g, "program_version");
    c.scene_toml = h5::read_string_attr(g, "scene_toml");
    c.trajectory = h5::read_string_attr(g, "trajectory");
    c.strain = h5::read_double_attr(g, "strain");
    auto st = h5::read_int_attr(g, "step");
    if (st.size() != 1) throw InputError(bad + "/checkpoint@step is not one integer");
    c.step = (long)st[0];
    std::string stored_sum;
    if (H5Aexists(g, "run_id") > 0) c.run_id = h5::read_string_attr(g, "run_id");
    if (H5Aexists(g, "scene_hash") > 0) c.scene_hash = h5::read_string_attr(g, "scene_hash");
    if (H5Aexists(g, "checksum") > 0) stored_sum = h5::read_string_attr(g, "checksum");
    for (auto grp : {"/state/reals", "/run/reals"}) {
      h5::Id gg(H5Gopen2(file, grp, H5P_DEFAULT));
      for (auto& n : children(gg)) {
        auto v = h5::read_doubles(gg, n);
        if (std::string(grp) == "/state/reals") c.state.reals[unescape(n)] = std::move(v);
        else {
          if (v.size() != 1) throw InputError(bad + std::string(grp) + "/" + n + " is not a scalar");
          c.run_reals[unescape(n)] = v[0];
        }
      }
    }
    for (auto grp : {"/state/ints", "/run/ints"}) {
      h5::Id gg(H5Gopen2(file, grp, H5P_DEFAULT));
      for (auto& n : children(gg)) {
        auto v = h5::read_int64s(gg, n);
        if (std::string(grp) == "/state/ints") c.state.ints[unescape(n)] = std::move(v);
        else {
          if (v.size() != 1) throw InputError(bad + std::string(grp) + "/" + n + " is not a scalar");
          c.run_ints[unescape(n)] = v[0];
        }
      }
    }
    c.format_version = 1;
    if (H5Aexists(g, "format_version") > 0) {
      auto fv = h5::read_int_attr(g, "format_version");
      if (fv.size() != 1 || fv[0] < 1) throw InputError(bad + "/checkpoint@format_version is not a version number");
      c.format_version = (int)fv[0];
    }
    // the payload checksum (of every value as read back; version 1-2: with the /config copy)
    auto verify_digest = [&] {
      if (stored_sum.empty()) return;
      const std::string sum = hex64(checkpoint_digest(c));
      if (sum != stored_sum)
        throw InputError(path + ": checkpoint is corrupt: its checksum does not match its contents "
                                "(stored " + stored_sum + ", computed " + sum +
                         "); restart from an earlier checkpoint or start the run again");
      c.has_checksum = true;
    };
    if (c.format_version >= 3) {
      verify_digest();
      try {
        c.config = restart_configuration(c.state);
      } catch (const InputError& e) {
        throw InputError(path + ": invalid checkpoint: " + e.what());
      }
      return c;
    }
    if (!h5::exists(file, "/config")) throw InputError(bad + "missing group /config");
    h5::Id cg(H5Gopen2(file, "/config", H5P_DEFAULT));
    auto d = h5::read_int_attr(cg, "dim");
    if (d.size() != 1 || (d[0] != 2 && d[0] != 3)) throw InputError(bad + "/config@dim is not 2 or 3");
    c.config.dim = (int)d[0];
    c.config.lx = h5::read_double_attr(cg, "lx");
    c.config.ly = h5::read_double_attr(cg, "ly");
    c.config.lz = h5::read_double_attr(cg, "lz");
    c.config.shear_disp = h5::read_double_attr(cg, "shear_disp");
    c.config.strain = h5::read_double_attr(cg, "strain");
    c.config.pos = h5::read_doubles(cg, "pos");
    c.config.radius = h5::read_doubles(cg, "radius");
    auto sp = h5::read_int64s(cg, "species");
    c.config.species.assign(sp.begin(), sp.end());
    if (c.config.pos.size() != 3 * c.config.radius.size() ||
        c.config.species.size() != c.config.radius.size())
      throw InputError(bad + "/config arrays have inconsistent sizes");
    verify_digest();
    // versions 1-2 did not store species in the state: from /config (input order) by perm
    if (!c.state.ints.count("species")) {
      const size_t n = c.config.radius.size();
      std::vector<long long> sp(n);
      auto pm = c.state.ints.find("perm");
      for (size_t i = 0; i < n; ++i) {
        const long long o = pm != c.state.ints.end() && pm->second.size() == n ? pm->second[i] : (long long)i;
        if (o < 0 || o >= (long long)n) throw InputError(path + ": invalid checkpoint: /state/ints/perm out of range");
        sp[i] = c.config.species[(size_t)o];
      }
      c.state.ints["species"] = sp;
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(bad + e.what());
  }
  return c;
}

}  // namespace lfdem
