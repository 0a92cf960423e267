#include "analysis/h5_io.hpp"
#include "src/io/h5md.hpp"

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

// The writer of ANALYSIS.h5 on the one HDF5 layer (src/io/h5md.hpp).
namespace {
using h5::Id;
void put(hid_t loc, const std::string& name, const std::vector<double>& v, std::vector<hsize_t> dims = {}) {
  if (dims.empty()) dims = {(hsize_t)v.size()};
  h5::write_array(loc, name, v, dims);
}
void put_i(hid_t loc, const std::string& name, const std::vector<long long>& v) { h5::write_vector(loc, name, v); }
void attr(hid_t loc, const std::string& name, double v) { h5::write_double_attr(loc, name, v); }
void attr_s(hid_t loc, const std::string& name, const std::string& v) { h5::write_string_attr(loc, name, v); }
Id group(hid_t loc, const std::string& name) { return h5::create_group(loc, name); }
}  // namespace

double trajectory_window_start(const std::string& traj, double fallback) {
  std::string text;
  try {
    text = TrajectoryReader(traj).scene_toml();
  } catch (const std::exception&) {
    return fallback;  // the reader of the trajectory itself reports what is wrong with it
  }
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
  h5::quiet_errors();
  Id f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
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
        const std::vector<hsize_t> dims = {(hsize_t)fr.size(), (hsize_t)fr.front().N};
        std::vector<int> lab;
        lab.reserve(dims[0] * dims[1]);
        for (const auto& x : fr) {
          for (int i = 0; i < (int)dims[1]; ++i)
            lab.push_back(i < (int)x.rigid_label.size() ? x.rigid_label[i] : -1);
        }
        h5::write_array(g, "rigid_label", lab, dims);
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
