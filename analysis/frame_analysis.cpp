#include "analysis/frame_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace lfdem::analysis {

const char* reading_name(RigidReading r) {
  switch (r) {
    case RigidReading::member: return "member";
    case RigidReading::interior: return "interior";
    case RigidReading::allnbr: return "allnbr_rigid";
    case RigidReading::isolated: return "isolated";
  }
  return "?";
}

Network frame_network(const HostFrame& f) {
  Network net;
  net.N = f.N;
  const size_t M = f.c_p0.size();
  if (f.c_p1.size() != M || f.c_state.size() != M)
    throw std::invalid_argument("frame_network: contact arrays of different lengths");
  net.ci = f.c_p0;
  net.cj = f.c_p1;
  net.ncons.resize(M);
  for (size_t m = 0; m < M; ++m) net.ncons[m] = f.c_state[m] == 2 ? 2 : (f.c_state[m] == 3 ? 1 : 0);
  const bool twod = f.dim == 2;
  net.lattice = twod ? Lattice::box2d(f.lx, f.lz, f.shear_disp) : Lattice::box3d(f.lx, f.ly, f.lz, f.shear_disp);
  if (f.pos.size() == 3 * (size_t)f.N && f.lx > 0 && f.lz > 0) {
    net.has_geometry = true;
    const int dim = twod ? 2 : 3;
    net.pos.resize(dim * (size_t)f.N);
    for (int i = 0; i < f.N; ++i) {
      if (twod) { net.pos[2 * i] = f.pos[3 * i]; net.pos[2 * i + 1] = f.pos[3 * i + 2]; }
      else for (int d = 0; d < 3; ++d) net.pos[3 * i + d] = f.pos[3 * i + d];
    }
    net.radius = f.radius;
    net.shift.assign(dim * M, 0);
    if (f.c_image.size() == 3 * M) {
      for (size_t m = 0; m < M; ++m) {
        if (twod) { net.shift[2 * m] = f.c_image[3 * m]; net.shift[2 * m + 1] = f.c_image[3 * m + 2]; }
        else for (int d = 0; d < 3; ++d) net.shift[3 * m + d] = f.c_image[3 * m + d];
      }
    } else {
      // no stored images: the minimum image of the stored positions (the engine's geometry)
      const LEBox box{f.lx, twod ? 0.0 : f.ly, f.lz, f.shear_disp, twod};
      for (size_t m = 0; m < M; ++m) {
        int i = f.c_p0[m], j = f.c_p1[m];
        double dx = f.pos[3 * j] - f.pos[3 * i], dy = f.pos[3 * j + 1] - f.pos[3 * i + 1],
               dz = f.pos[3 * j + 2] - f.pos[3 * i + 2];
        int nx, ny, nz;
        box.min_image(dx, dy, dz, nx, ny, nz);
        if (twod) { net.shift[2 * m] = nx; net.shift[2 * m + 1] = nz; }
        else { net.shift[3 * m] = nx; net.shift[3 * m + 1] = ny; net.shift[3 * m + 2] = nz; }
      }
    }
  }
  return net;
}

namespace {
void init_acc(MotionAccumulator& acc, const HostFrame& f, const AnalysisOptions& opt, const std::vector<std::string>& pops) {
  acc.init = true;
  acc.dim = f.dim;
  acc.a_s = f.radius.empty() ? 1.0 : *std::min_element(f.radius.begin(), f.radius.end());
  if (!(acc.a_s > 0)) acc.a_s = 1.0;
  double half = 0.5 * std::min(f.lx, f.lz);
  if (f.dim == 3) half = std::min(half, 0.5 * f.ly);
  double rmax = opt.rmax > 0 ? opt.rmax * acc.a_s : half;
  rmax = std::min(rmax, half);
  for (auto* c : {&acc.Cvx, &acc.Cvy, &acc.Cvz, &acc.Cw}) c->init(opt.dr * acc.a_s, rmax);
  acc.rt_dr = opt.rt_dr * acc.a_s;
  acc.nr = std::max(1, (int)std::ceil(std::min(opt.rt_rmax * acc.a_s, half) / acc.rt_dr - 1e-9));
  acc.nt = std::max(1, opt.rt_ntheta);
  for (int p = 0; p < 3; ++p) { acc.rt_sum[p].assign((size_t)acc.nr * acc.nt, 0.0); acc.rt_cnt[p].assign((size_t)acc.nr * acc.nt, 0.0); }
  acc.pdf_all.init(-opt.pdf_max, opt.pdf_max, opt.pdf_bins);
  acc.pop_names = pops;
  acc.pdf_in.assign(pops.size(), Histogram{});
  acc.pdf_out.assign(pops.size(), Histogram{});
  for (size_t p = 0; p < pops.size(); ++p) {
    acc.pdf_in[p].init(-opt.pdf_max, opt.pdf_max, opt.pdf_bins);
    acc.pdf_out[p].init(-opt.pdf_max, opt.pdf_max, opt.pdf_bins);
  }
  acc.mom_in.assign(pops.size(), Moments{});
  acc.mom_out.assign(pops.size(), Moments{});
}
}  // namespace

FrameResult analyze_frame(const HostFrame& f, const AnalysisOptions& opt, MotionAccumulator* acc) {
  FrameResult r;
  r.strain = f.strain;
  r.shear_rate = f.shear_rate;
  r.step = f.step;
  r.N = f.N;
  r.dim = f.dim;
  const int N = f.N;
  const bool twod = f.dim == 2;
  Network net = frame_network(f);
  const int M = net.M();
  std::vector<char> in_net(N, 0);
  for (int m = 0; m < M; ++m) {
    if (net.ncons[m] <= 0) continue;
    ++r.n_frictional;
    if (net.ncons[m] == 1) ++r.n_sliding;
    in_net[net.ci[m]] = in_net[net.cj[m]] = 1;
  }
  for (int i = 0; i < N; ++i) r.n_net += in_net[i];
  r.Z = N > 0 ? 2.0 * r.n_frictional / N : 0;
  r.Z_net = r.n_net > 0 ? 2.0 * r.n_frictional / r.n_net : 0;
  r.sliding_fraction = r.n_frictional > 0 ? (double)r.n_sliding / r.n_frictional : 0;

  // populations for conditional statistics
  std::vector<std::string> pop_names;
  std::vector<std::vector<char>> pops;
  if (twod) {
    RigidityAnalysis ra = analyze_rigidity(net, true);
    const auto& pg = ra.pg;
    r.rigidity = true;
    r.rank = pg.rank;
    r.redundant = pg.redundant;
    r.dof = pg.dof;
    r.n_clusters = pg.n_clusters;
    r.largest_cluster = ra.largest_cluster;
    r.n_member = ra.n_member;
    r.n_interior = ra.n_interior;
    r.n_allnbr = ra.n_allnbr_rigid;
    r.n_isolated_member = ra.n_isolated_member;
    r.n_overcon_contacts = (int)pg.n_overcon_contacts;
    r.cluster_sizes = pg.cluster_size;
    r.rigid_label = pg.particle_label;
    for (int c = 0; c < pg.n_clusters; ++c) r.n_wrapping_clusters += ra.has_wrap && ra.cluster_wrap_rank[c] > 0;
    if (N > 0) {
      r.m_rig[0] = (double)ra.n_member / N;
      r.m_rig[1] = (double)ra.n_interior / N;
      r.m_rig[2] = (double)ra.n_allnbr_rigid / N;
      r.m_rig[3] = (double)ra.n_isolated_member / N;
    }
    std::vector<char> inside(N, 0);
    for (int i = 0; i < N; ++i) {
      int c = pg.particle_label[i];
      if (c < 0) continue;
      switch (opt.inside) {
        case RigidReading::member: inside[i] = 1; break;
        case RigidReading::interior: inside[i] = ra.particle_interior[i]; break;
        case RigidReading::allnbr: inside[i] = ra.particle_allnbr_rigid[i]; break;
        case RigidReading::isolated: inside[i] = ra.cluster_isolated[c]; break;
      }
    }
    pop_names.push_back(std::string("rigid_") + reading_name(opt.inside));
    pops.push_back(std::move(inside));
    // cluster rotation (needs velocities and geometry)
    if (net.has_geometry && f.vel.size() == 3 * (size_t)N) {
      std::vector<std::vector<int>> members(pg.n_clusters);
      for (int i = 0; i < N; ++i)
        if (pg.particle_label[i] >= 0) members[pg.particle_label[i]].push_back(i);
      const double gd = f.shear_rate;
      for (int c = 0; c < pg.n_clusters; ++c) {
        const auto& mem = members[c];
        std::vector<double> pu(3 * mem.size()), vna(3 * mem.size()), vlab(3 * mem.size()), w(mem.size());
        for (size_t q = 0; q < mem.size(); ++q) {
          int i = mem[q];
          const auto& m = ra.winding.offset[i];
          pu[3 * q] = f.pos[3 * i] + m[0] * net.lattice.A[0][0] + m[1] * net.lattice.A[1][0];
          pu[3 * q + 1] = 0;
          pu[3 * q + 2] = f.pos[3 * i + 2] + m[1] * net.lattice.A[1][1];
          vna[3 * q] = f.vel[3 * i] - gd * f.pos[3 * i + 2];
          vna[3 * q + 1] = f.vel[3 * i + 1];
          vna[3 * q + 2] = f.vel[3 * i + 2];
          // lab-frame velocity of the image crossed m[1] times through the sheared boundary
          vlab[3 * q] = f.vel[3 * i] + m[1] * gd * f.lz;
          vlab[3 * q + 1] = f.vel[3 * i + 1];
          vlab[3 * q + 2] = f.vel[3 * i + 2];
          double a = f.radius.size() == (size_t)N ? f.radius[i] : 1.0;
          w[q] = a * a;
        }
        r.Omega_nonaffine.push_back(cluster_rotation(pu, vna, w));
        r.Omega_lab.push_back(cluster_rotation(pu, vlab, w));
        r.Omega_size.push_back((int)mem.size());
        r.Omega_wrap.push_back(ra.cluster_wrap_rank[c]);
      }
    }
  }
  const auto& ks = twod ? opt.ks_2d : opt.ks_3d;
  for (int k : ks) {
    KClusters kc = k_neighbour_clusters(net, k, false);
    KFrame kf;
    kf.k = k;
    kf.n_kparticles = kc.n_kparticles;
    kf.n_kclusters = kc.n_kclusters;
    kf.largest = kc.largest;
    kf.largest_wrapping = kc.largest_wrapping;
    kf.percolating = kc.percolating;
    kf.extent_spanning = kc.extent_spanning;
    kf.perc_dir = kc.percolating_dir;
    r.kres.push_back(kf);
    if (!twod) {
      std::vector<char> inside(N, 0);
      for (int i = 0; i < N; ++i) inside[i] = kc.deg[i] >= k;
      pop_names.push_back("k" + std::to_string(k));
      pops.push_back(std::move(inside));
    }
  }

  // ----- motion
  const bool have_motion = f.vel.size() == 3 * (size_t)N && f.omega.size() == 3 * (size_t)N && N > 0;
  if (!have_motion) return r;
  const double gd = f.shear_rate;
  std::vector<double> vx(N), vy(N), vz(N), wt(N), wp(N);
  Moments fm;
  for (int i = 0; i < N; ++i) {
    vx[i] = f.vel[3 * i] - gd * f.pos[3 * i + 2];
    vy[i] = f.vel[3 * i + 1];
    vz[i] = f.vel[3 * i + 2];
    wt[i] = f.omega[3 * i + 1] - 0.5 * gd;
    wp[i] = gd != 0 ? wt[i] / gd : NAN;
    fm.add(wt[i]);
  }
  r.omega_std = fm.stddev();
  r.omega_kurtosis = fm.excess_kurtosis();
  if (!acc) return r;
  if (!acc->init) init_acc(*acc, f, opt, pop_names);
  for (int i = 0; i < N; ++i) {
    acc->w_tilde.add(wt[i]);
    if (std::isfinite(wp[i])) acc->w_prime.add(wp[i]);
    acc->pdf_all.add(wp[i]);
    for (size_t p = 0; p < pops.size() && p < acc->pdf_in.size(); ++p) {
      if (pops[p][i]) { acc->pdf_in[p].add(wp[i]); acc->mom_in[p].add(wp[i]); }
      else { acc->pdf_out[p].add(wp[i]); acc->mom_out[p].add(wp[i]); }
    }
  }
  acc->pdf_all.end_frame();
  for (size_t p = 0; p < acc->pdf_in.size(); ++p) { acc->pdf_in[p].end_frame(); acc->pdf_out[p].end_frame(); }
  if (!opt.correlations) return r;
  // fluctuations about this snapshot's mean
  auto demean = [&](std::vector<double>& a, RadialCorrelation& c) {
    double m = 0;
    for (double x : a) m += x;
    m /= N;
    for (double& x : a) { x -= m; c.var_sum += x * x; }
    c.var_n += N;
  };
  std::vector<double> dvx = vx, dvy = vy, dvz = vz, dw = wt;
  demean(dvx, acc->Cvx);
  demean(dvy, acc->Cvy);
  demean(dvz, acc->Cvz);
  demean(dw, acc->Cw);
  const std::vector<char>* ins = pops.empty() ? nullptr : &pops[0];
  LEBox box{f.lx, f.ly, f.lz, f.shear_disp, twod};
  const double rmax_c = acc->Cvx.rmax, rmax_rt = acc->nr * acc->rt_dr;
  double amax = f.radius.empty() ? 1.0 : *std::max_element(f.radius.begin(), f.radius.end());
  const double near_max = 2 * amax + opt.near_gap * acc->a_s;
  const double rsearch = std::max({rmax_c, rmax_rt, near_max});
  const double two_pi = 2 * M_PI, dth = two_pi / acc->nt;
  const bool rt_ok = std::isfinite(gd) && gd != 0;
  for_each_pair(box, f.pos, N, rsearch, [&](int i, int j, double dx, double, double dz, double rr) {
    if (rr < rmax_c) {
      acc->Cvx.add_pair(rr, dvx[i] * dvx[j]);
      acc->Cvy.add_pair(rr, dvy[i] * dvy[j]);
      acc->Cvz.add_pair(rr, dvz[i] * dvz[j]);
      acc->Cw.add_pair(rr, dw[i] * dw[j]);
    }
    double ai = f.radius.empty() ? 1.0 : f.radius[i], aj = f.radius.empty() ? 1.0 : f.radius[j];
    if (rr < ai + aj + opt.near_gap * acc->a_s) { acc->near_sum += dw[i] * dw[j]; acc->near_count += 1; }
    if (rt_ok && rr < rmax_rt) {
      int br = (int)(rr / acc->rt_dr);
      if (br >= acc->nr) return;
      double prod = wp[i] * wp[j];
      double th = std::atan2(dz, dx);  // (-pi, pi]
      for (int s = 0; s < 2; ++s) {    // both orderings: theta and theta + pi
        double t = s == 0 ? th : th + M_PI;
        t = std::fmod(t + M_PI, two_pi);
        if (t < 0) t += two_pi;
        int bt = std::min(acc->nt - 1, (int)(t / dth));
        size_t cell = (size_t)br * acc->nt + bt;
        acc->rt_sum[0][cell] += prod;
        acc->rt_cnt[0][cell] += 1;
        if (ins) {
          int nin = (*ins)[i] + (*ins)[j];
          int p = nin == 2 ? 1 : (nin == 1 ? 2 : -1);
          if (p > 0) { acc->rt_sum[p][cell] += prod; acc->rt_cnt[p][cell] += 1; }
        }
      }
    }
  });
  return r;
}

bool TrajectoryAnalysis::add(const HostFrame& f) {
  if (f.strain < opt_.from_strain) return false;
  frames_.push_back(analyze_frame(f, opt_, &acc_));
  return true;
}

TrajectorySummary TrajectoryAnalysis::summary() const {
  TrajectorySummary s;
  s.n_frames = (int)frames_.size();
  if (frames_.empty()) return s;
  const double T = (double)frames_.size();
  s.N = frames_[0].N;
  s.dim = frames_[0].dim;
  s.rigidity = frames_[0].rigidity;
  double m2[4] = {0, 0, 0, 0};
  for (const auto& f : frames_) {
    s.Z += f.Z / T;
    s.Z_net += f.Z_net / T;
    s.sliding_fraction += f.sliding_fraction / T;
    for (int q = 0; q < 4; ++q) { s.m_rig[q] += f.m_rig[q] / T; m2[q] += f.m_rig[q] * f.m_rig[q] / T; }
    s.N_C += f.n_clusters / T;
    s.largest_cluster += f.largest_cluster / T;
    for (int c : f.cluster_sizes) ++s.cluster_size_hist[c];
    s.Omega_nonaffine.insert(s.Omega_nonaffine.end(), f.Omega_nonaffine.begin(), f.Omega_nonaffine.end());
    s.Omega_lab.insert(s.Omega_lab.end(), f.Omega_lab.begin(), f.Omega_lab.end());
  }
  for (int q = 0; q < 4; ++q) {
    double var = std::max(0.0, m2[q] - s.m_rig[q] * s.m_rig[q]);
    s.m_rig_std[q] = std::sqrt(var);
    s.chi_rig[q] = s.N * var;
  }
  const auto& k0 = frames_[0].kres;
  for (size_t q = 0; q < k0.size(); ++q) {
    s.ks.push_back(k0[q].k);
    double fp = 0, fe = 0;
    std::array<double, 3> fd{{0, 0, 0}};
    for (const auto& f : frames_) {
      if (q >= f.kres.size()) continue;
      fp += f.kres[q].percolating / T;
      fe += f.kres[q].extent_spanning / T;
      for (int d = 0; d < 3; ++d) fd[d] += f.kres[q].perc_dir[d] / T;
    }
    s.f_perc.push_back(fp);
    s.f_extent.push_back(fe);
    s.f_perc_dir.push_back(fd);
  }
  if (acc_.init) {
    s.r0_vx = acc_.Cvx.r0();
    s.r0_vz = acc_.Cvz.r0();
    double var = acc_.Cw.var_n > 0 ? acc_.Cw.var_sum / acc_.Cw.var_n : 0;
    if (acc_.near_count > 0 && var > 0) s.C_omega_near = acc_.near_sum / acc_.near_count / var;
    s.omega_std = acc_.w_tilde.stddev();
    s.omega_kurtosis = acc_.w_tilde.excess_kurtosis();
    s.omega_prime_std = acc_.w_prime.stddev();
  }
  return s;
}

}  // namespace lfdem::analysis
