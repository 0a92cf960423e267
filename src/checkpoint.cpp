// Atomic HDF5 checkpoints of a run (see checkpoint.hpp for the layout).
#include "src/checkpoint.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <stdexcept>

#include "src/errors.hpp"
#include "src/h5md.hpp"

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

}  // namespace

void write_checkpoint(const std::string& path, const Checkpoint& c) {
  h5::quiet_errors();
  const std::string tmp = path + ".tmp." + std::to_string((long)::getpid());
  try {
    {
      hid_t f = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
      if (f < 0) throw InputError(tmp + ": cannot create the checkpoint file");
      h5::Id file(f);
      h5::Id g = group(file, "checkpoint");
      h5::write_string_attr(g, "format", "lfdem-checkpoint");
      h5::write_int_attr(g, "format_version", {1});
      h5::write_string_attr(g, "program_version", c.program_version);
      h5::write_string_attr(g, "scene_toml", c.scene_toml);
      h5::write_string_attr(g, "trajectory", c.trajectory);
      h5::write_double_attr(g, "strain", c.strain);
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
      h5::Id cg = group(file, "config");
      h5::write_int_attr(cg, "dim", {c.config.dim});
      h5::write_double_attr(cg, "lx", c.config.lx);
      h5::write_double_attr(cg, "ly", c.config.ly);
      h5::write_double_attr(cg, "lz", c.config.lz);
      h5::write_double_attr(cg, "shear_disp", c.config.shear_disp);
      h5::write_double_attr(cg, "strain", c.config.strain);
      h5::write_vector(cg, "pos", c.config.pos);
      h5::write_vector(cg, "radius", c.config.radius);
      h5::write_vector(cg, "species",
                       std::vector<long long>(c.config.species.begin(), c.config.species.end()));
      if (H5Fflush(file, H5F_SCOPE_GLOBAL) < 0) throw std::runtime_error("flush failed");
    }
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
  if (H5Fis_hdf5(path.c_str()) <= 0) throw InputError(path + ": not an HDF5 file");
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw InputError(path + ": HDF5 file cannot be opened (corrupt or truncated)");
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
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(bad + e.what());
  }
  return c;
}

}  // namespace lfdem
