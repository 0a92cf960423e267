// H5MD-compatible trajectory writer and reader (HDF5 C API), layout of docs/interfaces.md.
#include "src/io/h5md.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "src/core/errors.hpp"
#include "src/io/h5_diagnose.hpp"
#include "src/io/observables.hpp"

namespace lfdem {

// The /observables names, values and setters: the registry of src/observables.hpp.
const std::vector<std::string>& observable_names() {
  static const std::vector<std::string> n = [] {
    std::vector<std::string> v;
    for (const auto& d : observable_registry())
      if (d.output) v.push_back(d.name);
    return v;
  }();
  return n;
}

double observable_value(const Observables& o, const std::string& n) {
  const ObservableDef* d = find_observable(n);
  if (!d || !d->output) throw std::invalid_argument("unknown observable " + n);
  return d->get(o);
}

void set_observable_value(Observables& o, const std::string& n, double v) {
  const ObservableDef* d = find_observable(n);
  if (!d || !d->output) throw std::invalid_argument("unknown observable " + n);
  d->set(o, v);
}

// ---------------------------------------------------------------------------------------------
namespace h5 {

void Id::reset() {
  if (id_ < 0) return;
  switch (H5Iget_type(id_)) {
    case H5I_FILE: H5Fclose(id_); break;
    case H5I_GROUP: H5Gclose(id_); break;
    case H5I_DATASET: H5Dclose(id_); break;
    case H5I_DATASPACE: H5Sclose(id_); break;
    case H5I_DATATYPE: H5Tclose(id_); break;
    case H5I_ATTR: H5Aclose(id_); break;
    case H5I_GENPROP_LST: H5Pclose(id_); break;
    default: break;
  }
  id_ = -1;
}

void quiet_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

namespace {
herr_t collect_error(unsigned, const H5E_error2_t* e, void* data) {
  auto* v = static_cast<std::vector<std::string>*>(data);
  if (e && e->desc) v->push_back(e->desc);
  return 0;
}
}  // namespace

std::string last_error(const std::string& what) {
  const int e = errno;
  std::vector<std::string> msgs;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, collect_error, &msgs);
  H5Eclear2(H5E_DEFAULT);
  bool nospace = e == ENOSPC;
  for (auto& m : msgs)
    if (m.find("No space left") != std::string::npos || m.find("errno = 28,") != std::string::npos)
      nospace = true;
  if (nospace) return what + " failed: no space left on device";
  for (auto& m : msgs) {  // the system error of a low-level write, if any
    auto p = m.find("error message = '");
    if (p != std::string::npos) {
      auto q = m.find('\'', p + 17);
      return what + " failed: " + m.substr(p + 17, q == std::string::npos ? std::string::npos : q - p - 17);
    }
  }
  if (!msgs.empty()) return what + " failed: HDF5: " + msgs.back();
  return what + " failed" + (e ? std::string(": ") + std::strerror(e) : std::string());
}



static void check(herr_t e, const std::string& what) {
  if (e < 0) throw std::runtime_error("HDF5 error: " + what);
}
static hid_t checked(hid_t id, const std::string& what) {
  if (id < 0) throw std::runtime_error("HDF5 error: " + what);
  return id;
}

bool exists(hid_t loc, const std::string& path) {
  size_t pos = 0;
  while (true) {
    size_t next = path.find('/', pos + 1);
    std::string prefix = path.substr(0, next);
    if (!prefix.empty() && prefix != "/") {
      htri_t r = H5Lexists(loc, prefix.c_str(), H5P_DEFAULT);
      if (r <= 0) return false;
    }
    if (next == std::string::npos) return true;
    pos = next;
  }
}

void write_string_attr(hid_t obj, const std::string& name, const std::string& value) {
  Id t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  Id sp(H5Screate(H5S_SCALAR));
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  Id a(checked(H5Acreate2(obj, name.c_str(), t, sp, H5P_DEFAULT, H5P_DEFAULT), "attribute " + name));
  const char* p = value.c_str();
  check(H5Awrite(a, t, &p), "write attribute " + name);
}

void write_string_array_attr(hid_t obj, const std::string& name,
                             const std::vector<std::string>& values) {
  Id t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  hsize_t n = values.size();
  Id sp(H5Screate_simple(1, &n, nullptr));
  Id a(checked(H5Acreate2(obj, name.c_str(), t, sp, H5P_DEFAULT, H5P_DEFAULT), "attribute " + name));
  std::vector<const char*> p;
  for (auto& s : values) p.push_back(s.c_str());
  check(H5Awrite(a, t, p.data()), "write attribute " + name);
}

void write_int_attr(hid_t obj, const std::string& name, const std::vector<int>& v) {
  hsize_t n = v.size();
  Id sp(n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr));
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  Id a(checked(H5Acreate2(obj, name.c_str(), H5T_STD_I32LE, sp, H5P_DEFAULT, H5P_DEFAULT),
               "attribute " + name));
  check(H5Awrite(a, H5T_NATIVE_INT, v.data()), "write attribute " + name);
}

void write_double_attr(hid_t obj, const std::string& name, double v) {
  Id sp(H5Screate(H5S_SCALAR));
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  Id a(checked(H5Acreate2(obj, name.c_str(), H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT),
               "attribute " + name));
  check(H5Awrite(a, H5T_NATIVE_DOUBLE, &v), "write attribute " + name);
}

static Id open_attr(hid_t obj, const std::string& name) {
  if (H5Aexists(obj, name.c_str()) <= 0) throw std::runtime_error("missing attribute " + name);
  return Id(checked(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "open attribute " + name));
}

std::string read_string_attr(hid_t obj, const std::string& name) {
  Id a = open_attr(obj, name);
  Id ft(H5Aget_type(a));
  if (H5Tget_class(ft) != H5T_STRING) throw std::runtime_error("attribute " + name + " is not a string");
  Id mt(H5Tcopy(ft));
  if (H5Tis_variable_str(ft) > 0) {
    char* p = nullptr;
    check(H5Aread(a, mt, &p), "read attribute " + name);
    std::string s = p ? p : "";
    if (p) H5free_memory(p);
    return s;
  }
  size_t n = H5Tget_size(ft);
  std::string buf(n, '\0');
  check(H5Aread(a, mt, &buf[0]), "read attribute " + name);
  auto z = buf.find('\0');
  if (z != std::string::npos) buf.resize(z);
  return buf;
}

std::vector<long long> read_int_attr(hid_t obj, const std::string& name) {
  Id a = open_attr(obj, name);
  Id ft(H5Aget_type(a));
  if (H5Tget_class(ft) != H5T_INTEGER) throw std::runtime_error("attribute " + name + " is not an integer");
  Id sp(H5Aget_space(a));
  hssize_t n = H5Sget_simple_extent_npoints(sp);
  std::vector<long long> v((size_t)std::max<hssize_t>(n, 0));
  if (n > 0) check(H5Aread(a, H5T_NATIVE_LLONG, v.data()), "read attribute " + name);
  return v;
}

double read_double_attr(hid_t obj, const std::string& name) {
  Id a = open_attr(obj, name);
  double v = 0;
  check(H5Aread(a, H5T_NATIVE_DOUBLE, &v), "read attribute " + name);
  return v;
}

template <class T>
static void write_vec_impl(hid_t loc, const std::string& name, const std::vector<T>& v,
                           hid_t ftype, hid_t mtype) {
  hsize_t n = v.size();
  Id sp(H5Screate_simple(1, &n, nullptr));
  Id d(checked(H5Dcreate2(loc, name.c_str(), ftype, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
               "create dataset " + name));
  if (n > 0) check(H5Dwrite(d, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "write " + name);
}
void write_vector(hid_t loc, const std::string& name, const std::vector<double>& v) {
  write_vec_impl(loc, name, v, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE);
}
void write_vector(hid_t loc, const std::string& name, const std::vector<long long>& v) {
  write_vec_impl(loc, name, v, H5T_STD_I64LE, H5T_NATIVE_LLONG);
}

template <class T>
static void write_array_impl(hid_t loc, const std::string& name, const std::vector<T>& v,
                             const std::vector<hsize_t>& dims, hid_t ftype, hid_t mtype) {
  hsize_t n = 1;
  for (auto d : dims) n *= d;
  if (n != v.size()) throw std::runtime_error("dataset " + name + ": shape does not match its data");
  Id sp(H5Screate_simple((int)dims.size(), dims.data(), nullptr));
  Id d(checked(H5Dcreate2(loc, name.c_str(), ftype, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
               "create dataset " + name));
  if (n > 0) check(H5Dwrite(d, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "write " + name);
}
void write_array(hid_t loc, const std::string& name, const std::vector<double>& v, const std::vector<hsize_t>& dims) {
  write_array_impl(loc, name, v, dims, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE);
}
void write_array(hid_t loc, const std::string& name, const std::vector<int>& v, const std::vector<hsize_t>& dims) {
  write_array_impl(loc, name, v, dims, H5T_STD_I32LE, H5T_NATIVE_INT);
}
Id create_group(hid_t loc, const std::string& name) {
  return Id(checked(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create group " + name));
}

std::vector<hsize_t> dims_of(hid_t loc, const std::string& path) {
  Id d(checked(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), "open dataset " + path));
  Id sp(H5Dget_space(d));
  int r = H5Sget_simple_extent_ndims(sp);
  if (r < 0) throw std::runtime_error("bad dataspace of " + path);
  std::vector<hsize_t> dims((size_t)r);
  if (r > 0) H5Sget_simple_extent_dims(sp, dims.data(), nullptr);
  return dims;
}

template <class T>
static std::vector<T> read_all(hid_t loc, const std::string& path, hid_t mtype) {
  Id d(checked(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), "open dataset " + path));
  Id sp(H5Dget_space(d));
  hssize_t n = H5Sget_simple_extent_npoints(sp);
  std::vector<T> v((size_t)std::max<hssize_t>(n, 0));
  if (n > 0) check(H5Dread(d, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "read " + path);
  return v;
}
std::vector<double> read_doubles(hid_t loc, const std::string& path) {
  return read_all<double>(loc, path, H5T_NATIVE_DOUBLE);
}
std::vector<long long> read_int64s(hid_t loc, const std::string& path) {
  return read_all<long long>(loc, path, H5T_NATIVE_LLONG);
}
std::vector<int> read_int32s(hid_t loc, const std::string& path) {
  return read_all<int>(loc, path, H5T_NATIVE_INT);
}

}  // namespace h5

// ---------------------------------------------------------------------------------------------
namespace {

using h5::Id;

bool file_exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

// File access: keep metadata in memory between flushes (no evictions), so that what is on
// disk after an H5Fflush stays consistent until the next flush.
Id make_fapl() {
  Id fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5AC_cache_config_t cfg;
  std::memset(&cfg, 0, sizeof cfg);
  cfg.version = H5AC__CURR_CACHE_CONFIG_VERSION;
  if (H5Pget_mdc_config(fapl, &cfg) >= 0) {
    cfg.evictions_enabled = false;
    cfg.incr_mode = H5C_incr__off;
    cfg.flash_incr_mode = H5C_flash_incr__off;
    cfg.decr_mode = H5C_decr__off;
    H5Pset_mdc_config(fapl, &cfg);
  }
  return fapl;
}

Id make_group(hid_t loc, const char* name) {
  hid_t g = H5Gcreate2(loc, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (g < 0) throw std::runtime_error(std::string("HDF5 error: create group ") + name);
  return Id(g);
}

// Extendable dataset [0, tail...] chunked along the first axis.
void create_ext(hid_t loc, const std::string& path, hid_t ftype, std::vector<hsize_t> tail,
                hsize_t chunk_rows) {
  std::vector<hsize_t> dims{0}, maxd{H5S_UNLIMITED}, chunk{chunk_rows};
  for (auto t : tail) { dims.push_back(t); maxd.push_back(t); chunk.push_back(std::max<hsize_t>(t, 1)); }
  Id sp(H5Screate_simple((int)dims.size(), dims.data(), maxd.data()));
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE));
  H5Pset_chunk(dcpl, (int)chunk.size(), chunk.data());
  hid_t d = H5Dcreate2(loc, path.c_str(), ftype, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  if (d < 0) throw std::runtime_error("HDF5 error: create dataset " + path);
  H5Dclose(d);
}

void append_rows(hid_t ds, hid_t mtype, hsize_t rows, const void* data) {
  if (rows == 0) return;
  Id sp0(H5Dget_space(ds));
  int r = H5Sget_simple_extent_ndims(sp0);
  std::vector<hsize_t> dims((size_t)r);
  H5Sget_simple_extent_dims(sp0, dims.data(), nullptr);
  std::vector<hsize_t> nd = dims;
  nd[0] += rows;
  if (H5Dset_extent(ds, nd.data()) < 0) throw std::runtime_error("HDF5 error: extend dataset");
  Id fs(H5Dget_space(ds));
  std::vector<hsize_t> start((size_t)r, 0), count = dims;
  start[0] = dims[0];
  count[0] = rows;
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  Id ms(H5Screate_simple(r, count.data(), nullptr));
  if (H5Dwrite(ds, mtype, ms, fs, H5P_DEFAULT, data) < 0)
    throw std::runtime_error("HDF5 error: write rows");
}

void read_rows(hid_t ds, hid_t mtype, hsize_t row0, hsize_t rows, void* out) {
  if (rows == 0) return;
  Id fs(H5Dget_space(ds));
  int r = H5Sget_simple_extent_ndims(fs);
  std::vector<hsize_t> dims((size_t)r);
  H5Sget_simple_extent_dims(fs, dims.data(), nullptr);
  std::vector<hsize_t> start((size_t)r, 0), count = dims;
  start[0] = row0;
  count[0] = rows;
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  Id ms(H5Screate_simple(r, count.data(), nullptr));
  if (H5Dread(ds, mtype, ms, fs, H5P_DEFAULT, out) < 0)
    throw std::runtime_error("HDF5 error: read rows");
}

void shrink_to(hid_t ds, hsize_t rows) {
  Id sp(H5Dget_space(ds));
  int r = H5Sget_simple_extent_ndims(sp);
  std::vector<hsize_t> dims((size_t)r);
  H5Sget_simple_extent_dims(sp, dims.data(), nullptr);
  if (dims[0] <= rows) return;
  dims[0] = rows;
  if (H5Dset_extent(ds, dims.data()) < 0) throw std::runtime_error("HDF5 error: truncate dataset");
}

const char* kFrameGroups[] = {"/particles/all/position", "/particles/all/velocity",
                              "/particles/all/angular_velocity", "/particles/all/box/edges"};
const char* kContactFrameSets[] = {"/contacts/step", "/contacts/strain", "/contacts/start",
                                   "/contacts/count"};
const char* kContactRowSets[] = {"/contacts/pairs", "/contacts/state", "/contacts/normal_force",
                                 "/contacts/tangential_force", "/contacts/image"};

// The simulation's reduced units as attributes `reduced_unit` (length a_s = the small radius,
// time 1/gammadot0). Not H5MD `unit` attributes (optional in H5MD): MDAnalysis' H5MDReader
// rejects every unit string outside its physical table, even with convert_units=False, so a
// `unit` of "a_s" would make our files unreadable there; see docs/interfaces.md.
void write_reduced_unit_attrs(hid_t file) {
  static const char* const units[][2] = {
      {"/particles/all/position/value", "a_s"},
      {"/particles/all/velocity/value", "a_s gammadot0"},
      {"/particles/all/angular_velocity/value", "gammadot0"},
      {"/particles/all/box/edges/value", "a_s"},
      {"/particles/all/radius", "a_s"},
      {"/particles/all/position/time", "gammadot0-1"},
      {"/particles/all/velocity/time", "gammadot0-1"},
      {"/particles/all/angular_velocity/time", "gammadot0-1"},
      {"/particles/all/box/edges/time", "gammadot0-1"}};
  for (auto& u : units) {
    Id d(h5::checked(H5Dopen2(file, u[0], H5P_DEFAULT), std::string("open dataset ") + u[0]));
    h5::write_string_attr(d, "reduced_unit", u[1]);
  }
}

double max_radius(const std::vector<double>& r) {
  return r.empty() ? 0.0 : *std::max_element(r.begin(), r.end());
}

std::vector<std::string> all_dataset_paths() {
  std::vector<std::string> v;
  for (auto g : kFrameGroups)
    for (auto s : {"/step", "/time", "/value"}) v.push_back(std::string(g) + s);
  for (auto s : kContactFrameSets) v.push_back(s);
  for (auto s : kContactRowSets) v.push_back(s);
  return v;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
TrajectoryWriter::~TrajectoryWriter() {
  try { close(); } catch (...) {}
}

void TrajectoryWriter::create(const std::string& path, const HostFrame& layout,
                              const std::string& scene_toml, const std::string& program_version,
                              bool force) {
  h5::quiet_errors();
  if (file_exists(path) && !force)
    throw InputError(path + ": output file exists; not overwriting it (use --force to replace it)");
  if (layout.N <= 0 || (int)layout.radius.size() != layout.N ||
      (int)layout.species.size() != layout.N)
    throw std::invalid_argument("TrajectoryWriter::create: layout frame without N radii/species");
  Id fapl = make_fapl();
  hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  if (f < 0) throw InputError(path + ": cannot create the HDF5 output file: " + h5::last_error("create"));
  file_ = Id(f);
  path_ = path;
  failed_ = false;
  dim_ = layout.dim;
  N_ = layout.N;
  frames_ = obs_rows_ = 0;
  contact_rows_ = 0;
  const hsize_t N = (hsize_t)N_;
  {
    Id g = make_group(file_, "h5md");
    h5::write_int_attr(g, "version", {1, 1});
    Id a = make_group(g, "author");
    const char* user = std::getenv("USER");
    h5::write_string_attr(a, "name", user && *user ? user : "unknown");
    Id c = make_group(g, "creator");
    h5::write_string_attr(c, "name", "lfdem-kokkos");
    h5::write_string_attr(c, "version", program_version);
  }
  {
    Id p = make_group(file_, "particles");
    Id all = make_group(p, "all");
    h5::write_vector(all, "radius", layout.radius);
    {
      hsize_t n = N;
      Id sp(H5Screate_simple(1, &n, nullptr));
      Id d(H5Dcreate2(all, "species", H5T_STD_I32LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
      H5Dwrite(d, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, layout.species.data());
    }
    {  // H5MD `id` (time independent): particle i has id i; the XDMF polyvertex connectivity
      hsize_t n = N;
      std::vector<int> id(N);
      for (int i = 0; i < N_; ++i) id[i] = i;
      Id sp(H5Screate_simple(1, &n, nullptr));
      Id d(H5Dcreate2(all, "id", H5T_STD_I32LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
      H5Dwrite(d, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, id.data());
    }
    Id box = make_group(all, "box");
    h5::write_int_attr(box, "dimension", {3});
    h5::write_string_array_attr(box, "boundary", {"periodic", "periodic", "periodic"});
    for (auto g : kFrameGroups) {
      Id gg = make_group(file_, g);
      create_ext(gg, "step", H5T_STD_I64LE, {}, 256);
      create_ext(gg, "time", H5T_IEEE_F64LE, {}, 256);
      if (std::string(g) == "/particles/all/box/edges")
        create_ext(gg, "value", H5T_IEEE_F64LE, {3, 3}, 64);
      else
        create_ext(gg, "value", H5T_IEEE_F64LE, {N, 3}, 1);
    }
  }
  {
    Id o = make_group(file_, "observables");
    for (auto& n : observable_names()) {
      Id g = make_group(o, n.c_str());
      const ObservableDef* d = find_observable(n);  // what it is, for readers (h5ls -v, h5py attrs)
      h5::write_string_attr(g, "description", d->description);
      h5::write_string_attr(g, "reduced_unit", d->unit);
      if (!d->lfdem.empty()) h5::write_string_attr(g, "lfdem_column", d->lfdem);
      create_ext(g, "step", H5T_STD_I64LE, {}, 256);
      create_ext(g, "time", H5T_IEEE_F64LE, {}, 256);
      create_ext(g, "value", H5T_IEEE_F64LE, {}, 256);
    }
  }
  {
    Id c = make_group(file_, "contacts");
    create_ext(c, "step", H5T_STD_I64LE, {}, 256);
    create_ext(c, "strain", H5T_IEEE_F64LE, {}, 256);
    create_ext(c, "start", H5T_STD_I64LE, {}, 256);
    create_ext(c, "count", H5T_STD_I64LE, {}, 256);
    create_ext(c, "pairs", H5T_STD_I32LE, {2}, 4096);
    create_ext(c, "state", H5T_STD_I32LE, {}, 4096);
    create_ext(c, "normal_force", H5T_IEEE_F64LE, {}, 4096);
    create_ext(c, "tangential_force", H5T_IEEE_F64LE, {3}, 4096);
    create_ext(c, "image", H5T_STD_I32LE, {3}, 4096);
  }
  {
    Id p = make_group(file_, "parameters");
    h5::write_string_attr(p, "scene_toml", scene_toml);
    h5::write_string_attr(p, "program_version", program_version);
    h5::write_int_attr(p, "dim", {dim_});
    h5::write_int_attr(p, "N", {N_});
    h5::write_int_attr(p, "frames_complete", {0});
  }
  write_reduced_unit_attrs(file_);
  y_edge_2d_ = 2 * max_radius(layout.radius);
  open_datasets();
  flush();
}

void TrajectoryWriter::check_ok() const {
  if (!file_.valid()) throw std::logic_error("TrajectoryWriter: not open");
  if (failed_) throw std::runtime_error(path_ + ": an earlier write failed; nothing more is written");
}

void TrajectoryWriter::fail(const std::string& what) {
  failed_ = true;
  throw std::runtime_error(path_ + ": " + h5::last_error(what));
}

void TrajectoryWriter::write_identity(const std::string& run_id, const std::string& scene_hash) {
  check_ok();
  try {
    Id pg(H5Gopen2(file_, "/parameters", H5P_DEFAULT));
    if (!pg.valid()) throw std::runtime_error("no /parameters");
    h5::write_string_attr(pg, "run_id", run_id);
    h5::write_string_attr(pg, "scene_hash", scene_hash);
  } catch (const std::exception&) {
    fail("writing the run identity");
  }
  flush();
}

void TrajectoryWriter::write_frames_complete(long long v) {
  Id pg(H5Gopen2(file_, "/parameters", H5P_DEFAULT));
  bool ok = pg.valid();
  if (ok && H5Aexists(pg, "frames_complete") > 0) {
    Id a(H5Aopen(pg, "frames_complete", H5P_DEFAULT));
    ok = a.valid() && H5Awrite(a, H5T_NATIVE_LLONG, &v) >= 0;
  } else if (ok) {
    Id sp(H5Screate(H5S_SCALAR));
    Id a(H5Acreate2(pg, "frames_complete", H5T_STD_I64LE, sp, H5P_DEFAULT, H5P_DEFAULT));
    ok = a.valid() && H5Awrite(a, H5T_NATIVE_LLONG, &v) >= 0;
  }
  if (!ok) fail("updating /parameters@frames_complete");
}

void TrajectoryWriter::open_datasets() {
  ds_.clear();
  obs_names_.clear();
  clear_queue();
  for (auto& p : all_dataset_paths()) {
    hid_t d = H5Dopen2(file_, p.c_str(), H5P_DEFAULT);
    if (d < 0) throw InputError(path_ + ": not an lfdem trajectory: missing dataset " + p);
    ds_.emplace(p, Id(d));
  }
  // observables: those the file has (a trajectory written by an older version lacks the newer
  // ones; appending to it keeps its set)
  for (auto& n : observable_names()) {
    const std::string g = "/observables/" + n;
    if (!h5::exists(file_, g + "/value")) continue;
    for (auto s : {"/step", "/time", "/value"}) {
      hid_t d = H5Dopen2(file_, (g + s).c_str(), H5P_DEFAULT);
      if (d < 0) throw InputError(path_ + ": not an lfdem trajectory: missing dataset " + g + s);
      ds_.emplace(g + s, Id(d));
    }
    obs_names_.push_back(n);
  }
}

void TrajectoryWriter::append(const std::string& path, int dim, int N, long keep_up_to_step) {
  h5::quiet_errors();
  if (!file_exists(path)) throw InputError(path + ": trajectory to append to does not exist");
  if (H5Fis_hdf5(path.c_str()) <= 0) throw InputError(path + ": not an HDF5 file");
  Id fapl = make_fapl();
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl);
  if (f < 0) throw InputError(path + ": cannot open the trajectory for appending");
  file_ = Id(f);
  path_ = path;
  try {
    if (!h5::exists(file_, "/parameters"))
      throw InputError(path + ": not an lfdem trajectory: missing /parameters");
    Id pg(H5Gopen2(file_, "/parameters", H5P_DEFAULT));
    auto fd = h5::read_int_attr(pg, "dim"), fn = h5::read_int_attr(pg, "N");
    if (fd.size() != 1 || fn.size() != 1 || fd[0] != dim || fn[0] != N)
      throw InputError(path + ": trajectory holds dim = " + std::to_string(fd.empty() ? 0 : fd[0]) +
                       ", N = " + std::to_string(fn.empty() ? 0 : fn[0]) +
                       "; this run has dim = " + std::to_string(dim) + ", N = " + std::to_string(N));
  } catch (const std::runtime_error& e) {
    file_.reset();
    if (dynamic_cast<const InputError*>(&e)) throw;
    throw InputError(path + ": not an lfdem trajectory: " + e.what());
  }
  dim_ = dim;
  N_ = N;
  if (!h5::exists(file_, "/particles/all/radius"))
    throw InputError(path + ": not an lfdem trajectory: missing dataset /particles/all/radius");
  y_edge_2d_ = 2 * max_radius(h5::read_doubles(file_, "/particles/all/radius"));
  write_reduced_unit_attrs(file_);
  open_datasets();
  // frames: keep those with step <= keep_up_to_step (steps are nondecreasing)
  auto steps = h5::read_int64s(file_, "/particles/all/position/step");
  hsize_t T = (hsize_t)(std::upper_bound(steps.begin(), steps.end(), (long long)keep_up_to_step) -
                        steps.begin());
  for (auto g : kFrameGroups)
    for (auto s : {"/step", "/time", "/value"}) T = std::min<hsize_t>(T, h5::dims_of(file_, std::string(g) + s)[0]);
  for (auto s : kContactFrameSets) T = std::min<hsize_t>(T, h5::dims_of(file_, s)[0]);
  {
    Id pg(H5Gopen2(file_, "/parameters", H5P_DEFAULT));
    if (pg.valid() && H5Aexists(pg, "frames_complete") > 0) {
      auto fc = h5::read_int_attr(pg, "frames_complete");
      if (fc.size() == 1 && fc[0] >= 0) T = std::min<hsize_t>(T, (hsize_t)fc[0]);
    }
  }
  for (auto g : kFrameGroups)
    for (auto s : {"/step", "/time", "/value"}) shrink_to(ds_.at(std::string(g) + s), T);
  for (auto s : kContactFrameSets) shrink_to(ds_.at(s), T);
  long long K = 0;
  if (T > 0) {
    long long st = 0, ct = 0;
    read_rows(ds_.at("/contacts/start"), H5T_NATIVE_LLONG, T - 1, 1, &st);
    read_rows(ds_.at("/contacts/count"), H5T_NATIVE_LLONG, T - 1, 1, &ct);
    K = st + ct;
  }
  for (auto s : kContactRowSets) shrink_to(ds_.at(s), (hsize_t)K);
  frames_ = (long)T;
  contact_rows_ = K;
  long rows = -1;
  for (auto& n : observable_names()) {
    if (!ds_.count("/observables/" + n + "/step")) continue;
    auto st = h5::read_int64s(file_, "/observables/" + n + "/step");
    hsize_t R = (hsize_t)(std::upper_bound(st.begin(), st.end(), (long long)keep_up_to_step) -
                          st.begin());
    for (auto s : {"/step", "/time", "/value"}) shrink_to(ds_.at("/observables/" + n + s), R);
    rows = rows < 0 ? (long)R : std::min(rows, (long)R);
  }
  obs_rows_ = std::max(rows, 0L);
  failed_ = false;
  write_frames_complete(frames_);
  flush();
}

void TrajectoryWriter::write_frame(const HostFrame& f) {
  check_ok();
  if (f.N != N_ || f.pos.size() != 3 * (size_t)N_ || f.vel.size() != 3 * (size_t)N_ ||
      f.omega.size() != 3 * (size_t)N_)
    throw std::invalid_argument("TrajectoryWriter::write_frame: frame size does not match N");
  const size_t M = f.c_p0.size();
  if (f.c_p1.size() != M || f.c_state.size() != M || f.c_fn.size() != M ||
      f.c_ft.size() != 3 * M || f.c_image.size() != 3 * M)
    throw std::invalid_argument("TrajectoryWriter::write_frame: inconsistent contact arrays");
  write_queued_rows();  // the rows before the frame first (never reordered)
  try {
    write_frame_rows(f);
  } catch (const std::runtime_error&) {
    fail("writing frame " + std::to_string(frames_) + " (step " + std::to_string(f.step) + ")");
  }
  flush();  // the frame's rows first ...
  write_frames_complete(frames_ + 1);  // ... then the count that makes them visible
  flush();
  ++frames_;
}

void TrajectoryWriter::move_to(const std::string& path) {
  check_ok();
  flush();
  if (std::rename(path_.c_str(), path.c_str()) != 0)
    throw std::runtime_error(path_ + ": cannot move the new trajectory to " + path + ": " +
                             std::strerror(errno));
  path_ = path;
}

void TrajectoryWriter::write_frame_rows(const HostFrame& f) {
  const size_t M = f.c_p0.size();
  long long step = f.step;
  double time = f.time;
  const std::string P = "/particles/all/";
  const std::pair<const char*, const std::vector<double>*> parts[] = {
      {"position", &f.pos}, {"velocity", &f.vel}, {"angular_velocity", &f.omega}};
  for (auto& [name, data] : parts) {
    append_rows(ds_.at(P + name + "/step"), H5T_NATIVE_LLONG, 1, &step);
    append_rows(ds_.at(P + name + "/time"), H5T_NATIVE_DOUBLE, 1, &time);
    append_rows(ds_.at(P + name + "/value"), H5T_NATIVE_DOUBLE, 1, data->data());
  }
  // 2D: a nominal y edge = the monolayer's thickness 2 a_max, so that the box is a 3D cell for
  // viewers (MDAnalysis); readers of 2D files take ly = 0
  const double ly = dim_ == 2 ? y_edge_2d_ : f.ly;
  double edges[9] = {f.lx, 0, 0, 0, ly, 0, f.shear_disp, 0, f.lz};
  append_rows(ds_.at(P + "box/edges/step"), H5T_NATIVE_LLONG, 1, &step);
  append_rows(ds_.at(P + "box/edges/time"), H5T_NATIVE_DOUBLE, 1, &time);
  append_rows(ds_.at(P + "box/edges/value"), H5T_NATIVE_DOUBLE, 1, edges);
  // contacts
  std::vector<int> pairs(2 * M);
  for (size_t k = 0; k < M; ++k) { pairs[2 * k] = f.c_p0[k]; pairs[2 * k + 1] = f.c_p1[k]; }
  append_rows(ds_.at("/contacts/pairs"), H5T_NATIVE_INT, M, pairs.data());
  append_rows(ds_.at("/contacts/state"), H5T_NATIVE_INT, M, f.c_state.data());
  append_rows(ds_.at("/contacts/normal_force"), H5T_NATIVE_DOUBLE, M, f.c_fn.data());
  append_rows(ds_.at("/contacts/tangential_force"), H5T_NATIVE_DOUBLE, M, f.c_ft.data());
  append_rows(ds_.at("/contacts/image"), H5T_NATIVE_INT, M, f.c_image.data());
  long long start = contact_rows_, count = (long long)M;
  double strain = f.strain;
  append_rows(ds_.at("/contacts/step"), H5T_NATIVE_LLONG, 1, &step);
  append_rows(ds_.at("/contacts/strain"), H5T_NATIVE_DOUBLE, 1, &strain);
  append_rows(ds_.at("/contacts/start"), H5T_NATIVE_LLONG, 1, &start);
  append_rows(ds_.at("/contacts/count"), H5T_NATIVE_LLONG, 1, &count);
  contact_rows_ += (long long)M;
}

namespace {
double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

void TrajectoryWriter::write_observables(const Observables& o) {
  check_ok();
  const double now = steady_seconds();
  if (q_step_.empty()) q_since_ = now;
  q_step_.push_back(o.step);
  q_time_.push_back(o.time);
  for (auto& n : obs_names_) q_val_.push_back(observable_value(o, n));
  ++obs_rows_;
  if ((int)q_step_.size() >= kRowBatch || now - q_since_ >= kRowFlushSeconds) flush();
}

void TrajectoryWriter::write_queued_rows() {
  if (q_step_.empty() || !file_.valid() || failed_) return;
  const hsize_t k = q_step_.size();
  const size_t m = obs_names_.size();
  const long long first = q_step_.front();
  try {
    std::vector<double> col(k);
    for (size_t i = 0; i < m; ++i) {
      const std::string g = "/observables/" + obs_names_[i];
      for (hsize_t r = 0; r < k; ++r) col[r] = q_val_[r * m + i];
      append_rows(ds_.at(g + "/step"), H5T_NATIVE_LLONG, k, q_step_.data());
      append_rows(ds_.at(g + "/time"), H5T_NATIVE_DOUBLE, k, q_time_.data());
      append_rows(ds_.at(g + "/value"), H5T_NATIVE_DOUBLE, k, col.data());
    }
  } catch (const std::runtime_error&) {
    clear_queue();
    fail("writing observables at step " + std::to_string(first));
  }
  clear_queue();
}

void TrajectoryWriter::clear_queue() {
  q_step_.clear();
  q_time_.clear();
  q_val_.clear();
}

void TrajectoryWriter::flush() {
  if (!file_.valid() || failed_) return;
  write_queued_rows();
  if (H5Fflush(file_, H5F_SCOPE_GLOBAL) < 0) fail("flush");
}

void TrajectoryWriter::close() {
  if (!file_.valid()) return;
  try {
    write_queued_rows();  // (flush() reports a failure; here, in a destructor too, it is only left)
  } catch (const std::runtime_error&) {
  }
  ds_.clear();
  if (!failed_) H5Fflush(file_, H5F_SCOPE_GLOBAL);
  file_.reset();
  H5Eclear2(H5E_DEFAULT);
}

// ---------------------------------------------------------------------------------------------
TrajectoryReader::TrajectoryReader(const std::string& path) : path_(path) {
  h5::quiet_errors();
  if (!file_exists(path)) throw InputError(path + ": no such file");
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw InputError(path + ": not an HDF5 file (no HDF5 signature; truncated or another format?)");
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw InputError(path + ": HDF5 file cannot be opened: " + h5::open_failure_reason(path));
  file_ = Id(f);
  const std::string bad = path + ": not an lfdem trajectory: ";
  long long frames_complete = -1;
  try {
    if (!h5::exists(file_, "/h5md")) throw InputError(bad + "missing group /h5md");
    if (!h5::exists(file_, "/parameters")) throw InputError(bad + "missing group /parameters");
    std::vector<std::string> req = all_dataset_paths();
    req.push_back("/particles/all/radius");
    req.push_back("/particles/all/species");
    for (auto& p : req)
      if (!h5::exists(file_, p)) throw InputError(bad + "missing dataset " + p);
    {
      Id pg(H5Gopen2(file_, "/parameters", H5P_DEFAULT));
      auto d = h5::read_int_attr(pg, "dim");
      auto n = h5::read_int_attr(pg, "N");
      if (d.size() != 1 || (d[0] != 2 && d[0] != 3))
        throw InputError(bad + "/parameters@dim is not 2 or 3");
      if (n.size() != 1 || n[0] < 1) throw InputError(bad + "/parameters@N is not a count");
      dim_ = (int)d[0];
      N_ = (int)n[0];
      scene_toml_ = h5::read_string_attr(pg, "scene_toml");
      version_ = h5::read_string_attr(pg, "program_version");
      if (H5Aexists(pg, "run_id") > 0) run_id_ = h5::read_string_attr(pg, "run_id");
      if (H5Aexists(pg, "scene_hash") > 0) scene_hash_ = h5::read_string_attr(pg, "scene_hash");
      if (H5Aexists(pg, "frames_complete") > 0) {
        auto fc = h5::read_int_attr(pg, "frames_complete");
        if (fc.size() == 1 && fc[0] >= 0) frames_complete = fc[0];
      }
    }
    radius_ = h5::read_doubles(file_, "/particles/all/radius");
    species_ = h5::read_int32s(file_, "/particles/all/species");
    if ((int)radius_.size() != N_ || (int)species_.size() != N_)
      throw InputError(bad + "/particles/all/radius or species does not hold N = " +
                       std::to_string(N_) + " entries");
    // frame count = the frames present in every per-frame dataset (and no more than the
    // writer marked complete)
    hsize_t T = ~(hsize_t)0;
    for (auto g : kFrameGroups) {
      std::string G(g);
      auto dv = h5::dims_of(file_, G + "/value");
      bool edges = G == "/particles/all/box/edges";
      if (dv.size() != 3 || (edges ? (dv[1] != 3 || dv[2] != 3) : (dv[1] != (hsize_t)N_ || dv[2] != 3)))
        throw InputError(bad + G + "/value has the wrong shape (expected [T, " +
                         (edges ? std::string("3, 3]") : std::to_string(N_) + ", 3]"));
      T = std::min({T, dv[0], h5::dims_of(file_, G + "/step")[0], h5::dims_of(file_, G + "/time")[0]});
    }
    for (auto s : kContactFrameSets) T = std::min(T, h5::dims_of(file_, s)[0]);
    auto steps = h5::read_int64s(file_, "/particles/all/position/step");
    auto times = h5::read_doubles(file_, "/particles/all/position/time");
    auto strains = h5::read_doubles(file_, "/contacts/strain");
    auto cs = h5::read_int64s(file_, "/contacts/start");
    auto cc = h5::read_int64s(file_, "/contacts/count");
    hsize_t K = ~(hsize_t)0;
    for (auto s : kContactRowSets) K = std::min(K, h5::dims_of(file_, s)[0]);
    if (frames_complete >= 0 && (hsize_t)frames_complete < T) {
      damage_ = std::to_string(T - (hsize_t)frames_complete) + " frame(s) not completely written";
      T = (hsize_t)frames_complete;
    }
    hsize_t t_ok = 0;
    while (t_ok < T && cs[t_ok] >= 0 && cc[t_ok] >= 0 && (hsize_t)(cs[t_ok] + cc[t_ok]) <= K) ++t_ok;
    if (t_ok < T)
      damage_ += std::string(damage_.empty() ? "" : "; ") + std::to_string(T - t_ok) +
                 " last frame(s) with missing contact rows dropped";
    T = t_ok;
    // the last frames must be readable (a write cut short by a full disk): drop those that are not
    for (int tries = 0; T > 0 && tries < 4; ++tries) {
      std::vector<double> row(3 * (size_t)N_);
      try {
        Id d(H5Dopen2(file_, "/particles/all/position/value", H5P_DEFAULT));
        read_rows(d, H5T_NATIVE_DOUBLE, T - 1, 1, row.data());
        break;
      } catch (const std::exception&) {
        --T;
        damage_ += std::string(damage_.empty() ? "" : "; ") + "unreadable frame " + std::to_string(T) + " dropped";
      }
    }
    steps_.assign(steps.begin(), steps.begin() + T);
    times_.assign(times.begin(), times.begin() + T);
    strains_.assign(strains.begin(), strains.begin() + T);
    c_start_.assign(cs.begin(), cs.begin() + T);
    c_count_.assign(cc.begin(), cc.begin() + T);
    for (auto& n : observable_names()) {
      Series s;
      const std::string g = "/observables/" + n;
      if (!h5::exists(file_, g + "/value")) continue;  // written by an older version
      s.step = h5::read_int64s(file_, g + "/step");
      s.time = h5::read_doubles(file_, g + "/time");
      s.value = h5::read_doubles(file_, g + "/value");
      size_t R = std::min({s.step.size(), s.time.size(), s.value.size()});
      s.step.resize(R); s.time.resize(R); s.value.resize(R);
      obs_[n] = std::move(s);
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(bad + e.what());
  }
}

int TrajectoryReader::n_observable_rows() const {
  size_t r = ~(size_t)0;
  for (auto& [n, s] : obs_) r = std::min(r, s.step.size());
  return obs_.empty() ? 0 : (int)r;
}

const TrajectoryReader::Series& TrajectoryReader::observable(const std::string& name) const {
  auto it = obs_.find(name);
  if (it == obs_.end()) throw InputError(path_ + ": no observable named '" + name + "'");
  return it->second;
}

void TrajectoryReader::warn_if_damaged() const {
  if (!damage_.empty())
    std::fprintf(stderr, "warning: %s: damaged trajectory (%s); using its first %d frames\n", path_.c_str(),
                 damage_.c_str(), n_frames());
}

void TrajectoryReader::read_frame(int t, HostFrame& f) const {
  const int T = n_frames();
  if (t < 0) t += T;
  if (t < 0 || t >= T)
    throw InputError(path_ + ": frame " + std::to_string(t) + " does not exist (the file holds " +
                     std::to_string(T) + " frames)");
  try {
    f = HostFrame();
    f.dim = dim_;
    f.N = N_;
    f.radius = radius_;
    f.species = species_;
    f.step = (long)steps_[t];
    f.time = times_[t];
    f.strain = strains_[t];
    f.pos.resize(3 * (size_t)N_);
    f.vel.resize(3 * (size_t)N_);
    f.omega.resize(3 * (size_t)N_);
    auto rd = [&](const std::string& p, hid_t mt, hsize_t row0, hsize_t rows, void* out) {
      Id d(H5Dopen2(file_, p.c_str(), H5P_DEFAULT));
      if (!d.valid()) throw std::runtime_error("cannot open " + p);
      read_rows(d, mt, row0, rows, out);
    };
    rd("/particles/all/position/value", H5T_NATIVE_DOUBLE, t, 1, f.pos.data());
    rd("/particles/all/velocity/value", H5T_NATIVE_DOUBLE, t, 1, f.vel.data());
    rd("/particles/all/angular_velocity/value", H5T_NATIVE_DOUBLE, t, 1, f.omega.data());
    double e[9];
    rd("/particles/all/box/edges/value", H5T_NATIVE_DOUBLE, t, 1, e);
    f.lx = e[0];
    f.ly = dim_ == 2 ? 0.0 : e[4];  // 2D files store the nominal thickness 2 a_max
    f.lz = e[8];
    f.shear_disp = e[6];
    const hsize_t s0 = (hsize_t)c_start_[t], M = (hsize_t)c_count_[t];
    std::vector<int> pairs(2 * M);
    f.c_p0.resize(M); f.c_p1.resize(M); f.c_state.resize(M); f.c_fn.resize(M);
    f.c_ft.resize(3 * M); f.c_image.resize(3 * M);
    rd("/contacts/pairs", H5T_NATIVE_INT, s0, M, pairs.data());
    rd("/contacts/state", H5T_NATIVE_INT, s0, M, f.c_state.data());
    rd("/contacts/normal_force", H5T_NATIVE_DOUBLE, s0, M, f.c_fn.data());
    rd("/contacts/tangential_force", H5T_NATIVE_DOUBLE, s0, M, f.c_ft.data());
    rd("/contacts/image", H5T_NATIVE_INT, s0, M, f.c_image.data());
    for (hsize_t k = 0; k < M; ++k) { f.c_p0[k] = pairs[2 * k]; f.c_p1[k] = pairs[2 * k + 1]; }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& ex) {
    throw InputError(path_ + ": cannot read frame " + std::to_string(t) + ": " + ex.what());
  }
  // observables of the same step
  f.obs = Observables();
  f.obs.step = f.step;
  f.obs.time = f.time;
  f.obs.strain = f.strain;
  f.obs.n_contacts = (int)f.c_p0.size();
  for (auto& [name, s] : obs_) {
    auto it = std::lower_bound(s.step.begin(), s.step.end(), (long long)f.step);
    if (it != s.step.end() && *it == f.step)
      set_observable_value(f.obs, name, s.value[(size_t)(it - s.step.begin())]);
  }
  f.shear_rate = f.obs.shear_rate;
  auto sr = obs_.find("shear_rate");
  if (sr != obs_.end() && !sr->second.step.empty() &&
      !std::binary_search(sr->second.step.begin(), sr->second.step.end(), (long long)f.step)) {
    // no row at the frame's step: the nearest recorded one (the analyses need a rate)
    const auto& st = sr->second.step;
    auto it = std::lower_bound(st.begin(), st.end(), (long long)f.step);
    size_t k = it == st.end() ? st.size() - 1 : (size_t)(it - st.begin());
    if (k > 0 && std::llabs(st[k - 1] - f.step) <= std::llabs(st[k] - f.step)) --k;
    f.shear_rate = sr->second.value[k];
  }
}

}  // namespace lfdem
