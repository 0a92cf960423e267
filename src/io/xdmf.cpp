// XDMF description of a trajectory (contract in src/xdmf.hpp).
#include "src/io/xdmf.hpp"

#include <hdf5.h>
#include <limits.h>
#include <stdlib.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "src/core/errors.hpp"
#include "src/io/h5md.hpp"

namespace lfdem {

namespace {

std::string dir_of(const std::string& p) {
  auto s = p.find_last_of('/');
  return s == std::string::npos ? std::string(".") : (s == 0 ? std::string("/") : p.substr(0, s));
}
std::string base_of(const std::string& p) {
  auto s = p.find_last_of('/');
  return s == std::string::npos ? p : p.substr(s + 1);
}
std::string real_path(const std::string& p) {
  char buf[PATH_MAX];
  if (!::realpath(p.c_str(), buf)) return p;
  return buf;
}
// How the XDMF file refers to `h5`: bare name when both live in the same directory.
// Xdmf3 splits "FILE:PATH|hyperslab" at ':' and '|', so such a name cannot be referred to.
std::string ref_path(const std::string& h5, const std::string& xdmf) {
  std::string r = real_path(dir_of(h5)) == real_path(dir_of(xdmf)) ? base_of(h5) : real_path(h5);
  if (r.find_first_of(":|") != std::string::npos)
    throw InputError(h5 + ": an XDMF file cannot refer to a file whose path holds ':' or '|' (" + r +
                     "); rename it or put the XDMF file next to it");
  return r;
}
std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}
// Text inside an XML comment: no "--" (and no trailing '-').
std::string comment_safe(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '-' && !o.empty() && o.back() == '-') o += ' ';
    o += c;
  }
  if (!o.empty() && o.back() == '-') o += ' ';
  return o;
}
std::string dims_str(const std::vector<hsize_t>& d) {
  std::string s;
  for (size_t i = 0; i < d.size(); ++i) s += (i ? " " : "") + std::to_string(d[i]);
  return s;
}

struct Analysis {
  std::string ref;
  std::vector<hsize_t> dims;              // [n, N]
  std::map<long long, hsize_t> row_of_step;  // trajectory step -> row of rigid_label
};

Analysis read_analysis(const std::string& path, const std::string& xdmf, int N,
                       const std::vector<long long>& traj_steps) {
  Analysis a;
  h5::quiet_errors();
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) throw InputError(path + ": no such file (analysis file)");
  if (H5Fis_hdf5(path.c_str()) <= 0) throw InputError(path + ": not an HDF5 file (analysis file)");
  h5::Id f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!f.valid()) throw InputError(path + ": cannot open the analysis file");
  for (const char* d : {"/frames/step", "/frames/rigid_label"})
    if (!h5::exists(f, d))
      throw InputError(path + ": missing dataset " + std::string(d) +
                       " (written by `lfdem analyze` on a 2D trajectory with rigidity)");
  std::vector<double> steps;
  try {
    a.dims = h5::dims_of(f, "/frames/rigid_label");
    steps = h5::read_doubles(f, "/frames/step");
  } catch (const std::exception& e) {
    throw InputError(path + ": " + e.what());
  }
  if (a.dims.size() != 2 || a.dims[1] != (hsize_t)N)
    throw InputError(path + ": /frames/rigid_label is [" + dims_str(a.dims) + "], expected [n, " +
                     std::to_string(N) + "] for the trajectory's N = " + std::to_string(N));
  if (steps.size() != a.dims[0])
    throw InputError(path + ": /frames/step holds " + std::to_string(steps.size()) +
                     " entries, /frames/rigid_label " + std::to_string(a.dims[0]) + " rows");
  for (hsize_t r = 0; r < a.dims[0]; ++r) a.row_of_step.emplace(std::llround(steps[r]), r);
  bool any = false;
  for (long long s : traj_steps) any = any || a.row_of_step.count(s);
  if (!any)
    throw InputError(path + ": none of its /frames/step is a frame of the trajectory (an analysis of "
                     "another trajectory?)");
  a.ref = ref_path(path, xdmf);
  return a;
}

}  // namespace

std::string xdmf_path_for(const std::string& traj_path) {
  for (const char* e : {".h5", ".hdf5"}) {
    std::string ext(e);
    if (traj_path.size() > ext.size() &&
        traj_path.compare(traj_path.size() - ext.size(), ext.size(), ext) == 0)
      return traj_path.substr(0, traj_path.size() - ext.size()) + ".xdmf";
  }
  return traj_path + ".xdmf";
}

int write_xdmf(const std::string& traj_path, const std::string& xdmf_path,
               const std::string& analysis_path) {
  std::vector<long long> steps;
  std::vector<double> strains;
  int N = 0, dim = 0;
  std::map<std::string, std::vector<hsize_t>> dims;  // on-disk shape of each per-frame dataset
  bool has_id = false;  // /particles/all/id = 0 .. N-1 (written since the XDMF support)
  {
    TrajectoryReader r(traj_path);  // validates the layout; InputError names what is missing
    if (r.n_frames() == 0) throw InputError(traj_path + ": the trajectory holds no frame");
    steps = r.frame_steps();
    strains = r.frame_strains();
    N = r.n();
    dim = r.dim();
  }
  {
    h5::quiet_errors();
    h5::Id f(H5Fopen(traj_path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
    if (!f.valid()) throw InputError(traj_path + ": cannot open the trajectory");
    for (const char* d : {"position", "velocity", "angular_velocity"}) {
      std::string p = std::string("/particles/all/") + d + "/value";
      dims[d] = h5::dims_of(f, p);
    }
    if (h5::exists(f, "/particles/all/id")) {
      auto id = h5::read_int32s(f, "/particles/all/id");
      has_id = (int)id.size() == N;
      for (int i = 0; has_id && i < N; ++i) has_id = id[i] == i;
    }
  }
  Analysis ana;
  if (!analysis_path.empty()) ana = read_analysis(analysis_path, xdmf_path, N, steps);

  const std::string H = xml_escape(ref_path(traj_path, xdmf_path));
  const std::string Nstr = std::to_string(N);
  std::ostringstream o;
  o.precision(17);
  o << "<?xml version=\"1.0\" ?>\n"
    << "<!-- written by lfdem-kokkos from " << comment_safe(base_of(traj_path)) << ": " << strains.size()
    << " frames of " << N << " particles (" << dim << "D" << (dim == 2 ? ", in the x-z plane, y = 0" : "")
    << "); Time = strain; lengths in units of the small radius a_s, velocities a_s gammadot0,"
    << " omega gammadot0. For ParaView's Xdmf3 readers (its default for .xdmf). Regenerate with:"
    << " lfdem convert TRAJ.h5 TRAJ.xdmf (option analysis ANALYSIS.h5 adds rigid_label) -->\n"
    << "<Xdmf Version=\"3.0\">\n<Domain>\n";
  // Every grid carries its own items: ParaView's Xdmf3 reader releases an item's data after its
  // first use, so an item shared (xi:include) by several grids is empty in all but the first.
  const bool with_labels = !analysis_path.empty();
  std::string connectivity;
  if (has_id) {
    connectivity = "<DataItem Dimensions=\"" + Nstr + "\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">" + H +
                   ":/particles/all/id</DataItem>\n";
  } else {  // trajectories written before /particles/all/id: inline 0 .. N-1
    connectivity = "<DataItem Dimensions=\"" + Nstr + "\" NumberType=\"Int\" Format=\"XML\">";
    for (int i = 0; i < N; ++i) connectivity += (i ? " " : "") + std::to_string(i);
    connectivity += "</DataItem>\n";
  }
  std::string no_label;
  if (with_labels) {
    no_label = "<DataItem Dimensions=\"" + Nstr + "\" NumberType=\"Int\" Format=\"XML\">";
    for (int i = 0; i < N; ++i) no_label += i ? " -1" : "-1";
    no_label += "</DataItem>\n";
  }
  o << "<Grid Name=\"trajectory\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  // row t of a [T, N, 3] dataset as an N x 3 array: an HDF5 hyperslab in Xdmf3's controller
  // syntax FILE:PATH|start:stride:count:dataspace
  auto slab = [&](const std::string& name, size_t t) {
    const auto& d = dims.at(name);
    std::ostringstream s;
    s << "<DataItem Dimensions=\"" << Nstr << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << H
      << ":/particles/all/" << name << "/value|" << t << " 0 0:1 1 1:1 " << Nstr << " 3:" << dims_str(d)
      << "</DataItem>\n";
    return s.str();
  };
  for (size_t t = 0; t < strains.size(); ++t) {
    o << "<Grid Name=\"frame " << t << "\" GridType=\"Uniform\">\n"
      << "<Time Value=\"" << strains[t] << "\"/>\n"
      << "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << Nstr << "\" NodesPerElement=\"1\">\n"
      << connectivity << "</Topology>\n"
      << "<Geometry GeometryType=\"XYZ\">\n" << slab("position", t) << "</Geometry>\n"
      << "<Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">\n"
      << slab("velocity", t) << "</Attribute>\n"
      << "<Attribute Name=\"omega\" AttributeType=\"Vector\" Center=\"Node\">\n"
      << slab("angular_velocity", t) << "</Attribute>\n"
      << "<Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">\n"
      << "<DataItem Dimensions=\"" << Nstr << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">"
      << H << ":/particles/all/radius</DataItem>\n</Attribute>\n"
      << "<Attribute Name=\"species\" AttributeType=\"Scalar\" Center=\"Node\">\n"
      << "<DataItem Dimensions=\"" << Nstr << "\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">"
      << H << ":/particles/all/species</DataItem>\n</Attribute>\n";
    if (with_labels) {
      o << "<Attribute Name=\"rigid_label\" AttributeType=\"Scalar\" Center=\"Node\">\n";
      auto it = ana.row_of_step.find(steps[t]);
      if (it == ana.row_of_step.end())
        o << no_label;
      else
        o << "<DataItem Dimensions=\"" << Nstr << "\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">"
          << xml_escape(ana.ref) << ":/frames/rigid_label|" << it->second << " 0:1 1:1 " << Nstr << ":"
          << dims_str(ana.dims) << "</DataItem>\n";
      o << "</Attribute>\n";
    }
    o << "</Grid>\n";
  }
  o << "</Grid>\n</Domain>\n</Xdmf>\n";
  std::ofstream f(xdmf_path, std::ios::binary | std::ios::trunc);
  if (!f) throw InputError(xdmf_path + ": cannot write the XDMF file");
  f << o.str();
  f.close();
  if (!f) throw InputError(xdmf_path + ": write failed");
  return (int)strains.size();
}

}  // namespace lfdem
