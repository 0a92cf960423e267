// `lfdem sweep collect` (see sweep_collect.hpp).
#include "src/app/sweep_collect.hpp"

#include <toml++/toml.h>

#include <hdf5.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/frame_analysis.hpp"
#include "analysis/h5_io.hpp"
#include "analysis/state_diagram.hpp"
#include "analysis/statistics.hpp"
#include "src/core/errors.hpp"
#include "src/io/file_guard.hpp"
#include "src/io/h5md.hpp"
#include "src/scene.hpp"

namespace lfdem {

namespace {

const char* const kReadings[4] = {"member", "interior", "allnbr_rigid", "isolated"};

bool exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}
std::string read_text(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

struct Row {
  std::string name, state, note, mode;
  int index = 0, N = 0, dim = 0;
  std::vector<std::pair<std::string, std::string>> values;
  double phi = NAN, sigma = NAN, strain = NAN, wall_s = NAN, s_per_strain = NAN;
  double win_from = NAN, win_to = NAN;
  int n_samples = 0, n_frames = 0;
  int stationary = -1;  // -1 not tested
  double mser_trunc = NAN, trend_z = NAN;
  analysis::MeanErr eta{NAN, NAN}, gdot{NAN, NAN}, Z{NAN, NAN};
  std::map<std::string, double> a;  // analysis quantities by column name
};

// analysis of one point: read analysis.h5 made with this window, or make it
void point_analysis(const std::string& dir, double W, Row& r) {
  const std::string traj = dir + "/traj.h5", ana = dir + "/analysis.h5";
  bool fresh = false;
  if (exists(ana) && mtime_ns(ana) >= mtime_ns(traj)) {
    h5::quiet_errors();
    hid_t f = H5Fopen(ana.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f >= 0) {
      h5::Id F(f);
      try {
        fresh = std::fabs(h5::read_double_attr(F, "from_strain") - W) <= 1e-12 * std::max(1.0, W);
      } catch (const std::exception&) {
        fresh = false;
      }
    }
  }
  if (!fresh) {
    analysis::AnalysisOptions opt;
    opt.from_strain = W;
    TrajectoryReader rd(traj);
    rd.warn_if_damaged();
    analysis::TrajectoryAnalysis ta(opt);
    int used = 0;
    for (int t = 0; t < rd.n_frames(); ++t)
      if (rd.frame_strains()[t] >= W - 1e-12) used += ta.add(rd.frame(t));
    if (used == 0) {
      r.note += (r.note.empty() ? "" : "; ") + std::string("no frame in the window");
      return;
    }
    analysis::write_analysis_h5(ana, ta, traj);
    std::cerr << "collect: " << r.name << ": analysed " << used << " frames (strain >= " << W << ") -> " << ana << "\n";
  }
  h5::quiet_errors();
  hid_t f = H5Fopen(ana.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw InputError(ana + ": cannot open the analysis file");
  h5::Id F(f);
  auto attr = [&](const std::string& n) {
    try {
      hid_t g = H5Gopen2(F, "/summary", H5P_DEFAULT);
      if (g < 0) return (double)NAN;
      h5::Id G(g);
      if (H5Aexists(G, n.c_str()) <= 0) return (double)NAN;
      return h5::read_double_attr(G, n);
    } catch (const std::exception&) {
      return (double)NAN;
    }
  };
  r.n_frames = (int)attr("n_frames");
  for (const char* k : {"Z_net", "N_C", "largest_cluster", "r0_vx", "r0_vz", "C_omega_near", "omega_std",
                        "omega_kurtosis", "omega_prime_std", "f_perc_k3", "f_perc_k4", "f_perc_k5"})
    r.a[k] = attr(k);
  const int N = r.N;
  // the uncertainty of the mean number of rigid clusters per frame (10 blocks of frames)
  r.a["N_C_sem"] = h5::exists(F, "/frames/n_clusters")
                       ? analysis::block_mean(h5::read_doubles(F, "/frames/n_clusters")).sem
                       : (double)NAN;
  for (int q = 0; q < 4; ++q) {
    std::string rd = kReadings[q];
    r.a["m_rig_" + rd] = attr("m_rig_" + rd);
    r.a["m_rig_std_" + rd] = attr("m_rig_std_" + rd);
    double chi = NAN, err = NAN;
    r.a["m_rig_sem_" + rd] = NAN;
    if (h5::exists(F, "/frames/m_rig_" + rd)) {
      auto m = h5::read_doubles(F, "/frames/m_rig_" + rd);
      r.a["m_rig_sem_" + rd] = analysis::block_mean(m).sem;
      auto cb = analysis::chi_bootstrap(m, N, 1000, 1000 + q);
      chi = cb.chi;
      err = cb.err;
    }
    r.a["chi_rig_" + rd] = chi;
    r.a["chi_rig_err_" + rd] = err;
  }
}

std::string csv_num(double x) {
  if (!std::isfinite(x)) return "nan";
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", x);
  return b;
}
std::string csv_str(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) {
    if (c == '"') o += '"';
    o += c == '\n' ? ' ' : c;
  }
  return o + "\"";
}
// string-array attribute; HDF5 has no empty string arrays, so an empty list writes nothing
void string_list_attr(hid_t obj, const std::string& name, const std::vector<std::string>& v) {
  if (!v.empty()) h5::write_string_array_attr(obj, name, v);
}
void write_text_atomic(const std::string& p, const std::string& t) {
  std::string tmp = p + ".tmp";
  {
    std::ofstream f(tmp, std::ios::trunc);
    f << t;
    if (!f) throw InputError(p + ": cannot write");
  }
  if (std::rename(tmp.c_str(), p.c_str()) != 0) throw InputError(p + ": cannot write");
}

// One column of sweep.csv / sweep.h5 /points: name, description (with unit), value.
struct Col {
  std::string name, doc;
  std::function<double(const Row&)> num;          // numeric columns
  std::function<std::string(const Row&)> text;    // text columns
};

std::vector<Col> columns(const std::vector<std::string>& axes) {
  std::vector<Col> c;
  auto N = [&](const std::string& n, const std::string& d, std::function<double(const Row&)> f) {
    c.push_back({n, d, std::move(f), nullptr});
  };
  auto T = [&](const std::string& n, const std::string& d, std::function<std::string(const Row&)> f) {
    c.push_back({n, d, nullptr, std::move(f)});
  };
  T("name", "state point folder name (points/NAME)", [](const Row& r) { return r.name; });
  N("index", "position in the sweep (first axis outermost)", [](const Row& r) { return r.index; });
  T("state", "done | jammed | diverged | failed | interrupted | running | pending", [](const Row& r) { return r.state; });
  for (size_t k = 0; k < axes.size(); ++k) {
    std::string key = axes[k];
    T(key, "axis value as given in the sweep file", [key](const Row& r) {
      for (auto& [kk, v] : r.values)
        if (kk == key) return v;
      return std::string();
    });
  }
  N("phi", "area (2D) or volume (3D) fraction", [](const Row& r) { return r.phi; });
  N("sigma", "imposed sigma/sigma0 (stress control; NaN under rate control)", [](const Row& r) { return r.sigma; });
  T("control", "stress or rate", [](const Row& r) { return r.mode; });
  N("N", "number of particles", [](const Row& r) { return r.N; });
  N("dim", "dimension", [](const Row& r) { return r.dim; });
  N("strain", "strain reached (for jammed points: where the run stopped)", [](const Row& r) { return r.strain; });
  N("window_from", "steady-state window start (strain)", [](const Row& r) { return r.win_from; });
  N("window_to", "window end (strain)", [](const Row& r) { return r.win_to; });
  N("n_samples", "observable rows in the window", [](const Row& r) { return r.n_samples; });
  N("stationary", "1: eta_r passes MSER and the trend test over the window, 0: not, -1: too short to test", [](const Row& r) { return r.stationary; });
  N("mser_truncation", "strain where MSER-5 would start the window", [](const Row& r) { return r.mser_trunc; });
  N("trend_z", "drift of eta_r over the window in standard errors", [](const Row& r) { return r.trend_z; });
  N("eta_r", "relative viscosity, mean over the window", [](const Row& r) { return r.eta.mean; });
  N("eta_r_sem", "block standard error of eta_r (10 blocks)", [](const Row& r) { return r.eta.sem; });
  N("gammadot", "<gammadot>/gammadot0 over the window", [](const Row& r) { return r.gdot.mean; });
  N("gammadot_sem", "block standard error of <gammadot>", [](const Row& r) { return r.gdot.sem; });
  N("Z", "frictional contacts per particle (2 N_frictional / N), mean over the window", [](const Row& r) { return r.Z.mean; });
  N("Z_sem", "block standard error of Z", [](const Row& r) { return r.Z.sem; });
  N("n_frames", "analysed frames in the window", [](const Row& r) { return r.n_frames; });
  auto A = [&](const std::string& k, const std::string& d) {
    N(k, d, [k](const Row& r) {
      auto it = r.a.find(k);
      return it == r.a.end() ? (double)NAN : it->second;
    });
  };
  A("Z_net", "mean frictional contact number of the contact network (particles with >= 1 frictional contact; NaN without contacts)");
  for (const char* rd : kReadings) {
    std::string s = rd;
    A("m_rig_" + s, "mean rigid fraction, reading " + s);
    A("m_rig_std_" + s, "std of m_rig over frames, reading " + s);
    A("m_rig_sem_" + s, "block standard error of the mean m_rig (10 blocks of frames), reading " + s);
    A("chi_rig_" + s, "chi_rig = N (<m^2> - <m>^2), reading " + s);
    A("chi_rig_err_" + s, "moving-block bootstrap error of chi_rig, reading " + s);
  }
  A("N_C", "mean number of rigid clusters per frame");
  A("N_C_sem", "block standard error of N_C (10 blocks of frames)");
  A("largest_cluster", "mean size of the largest rigid cluster (particles)");
  A("f_perc_k3", "fraction of frames with a winding k >= 3 cluster (2D)");
  A("f_perc_k4", "fraction of frames with a winding k >= 4 cluster (3D)");
  A("f_perc_k5", "fraction of frames with a winding k >= 5 cluster (3D)");
  A("r0_vx", "first zero of C_vx(r) (small radii)");
  A("r0_vz", "first zero of C_vz(r) (small radii)");
  A("omega_std", "std of omega~ = omega_y - gammadot/2 (gammadot0 units)");
  A("omega_kurtosis", "excess kurtosis of omega~");
  A("omega_prime_std", "std of omega' = omega~/gammadot");
  A("C_omega_near", "C_omega of near-contact pairs (gap < 0.1 a_s)");
  N("wall_s", "wall-clock seconds of the point's runs (all invocations)", [](const Row& r) { return r.wall_s; });
  N("s_per_strain", "wall seconds per unit strain", [](const Row& r) { return r.s_per_strain; });
  T("note", "what limits this row (window, stationarity, jamming)", [](const Row& r) { return r.note; });
  return c;
}

}  // namespace

int sweep_collect_main(int argc, char** argv) {
  std::string dir;
  double from = NAN;
  unsigned long long seed = 1;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto need = [&]() -> std::string {
      if (i + 1 >= argc) throw InputError("lfdem sweep collect: " + a + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      std::cout << "usage: lfdem sweep collect DIR [--from-strain G] [--seed S]\n"
                   "  Tabulates a sweep folder: DIR/sweep.csv (one row per state point), DIR/sweep_lines.csv\n"
                   "  (state-diagram lines per stress) and DIR/sweep.h5 (both, with a description of every\n"
                   "  column). --from-strain overrides the sweep's window start; --seed the bootstraps'.\n";
      return 0;
    } else if (a == "--from-strain") {
      std::string v = need();
      char* e = nullptr;
      from = std::strtod(v.c_str(), &e);
      if (e == v.c_str() || *e || !(from >= 0)) throw InputError("lfdem sweep collect: --from-strain needs a number >= 0, got '" + v + "'");
    } else if (a == "--seed") seed = std::strtoull(need().c_str(), nullptr, 10);
    else if (!a.empty() && a[0] == '-') throw InputError("lfdem sweep collect: unknown option " + a);
    else if (dir.empty()) dir = a;
    else throw InputError("lfdem sweep collect: more than one folder given");
  }
  if (dir.empty()) throw InputError("lfdem sweep collect: give the sweep folder (lfdem sweep collect DIR)");
  const std::string mf = dir + "/manifest.toml";
  if (!exists(mf))
    throw InputError(dir + ": not a sweep folder (no manifest.toml); make one with lfdem sweep SWEEP.toml");
  toml::table m;
  try {
    m = toml::parse(read_text(mf), mf);
  } catch (const toml::parse_error& e) {
    throw InputError(mf + ": damaged manifest: " + std::string(e.description()));
  }
  const double strain_target = m["strain"].value_or(0.0);
  const double W = std::isfinite(from) ? from : m["from_strain"].value_or(2.0);
  std::vector<std::string> axes;
  if (auto arr = m["axes"].as_array())
    for (auto& e : *arr) axes.push_back(e.value_or(std::string()));

  std::vector<Row> rows;
  int n_unfinished = 0, n_short = 0, n_nonstat = 0;
  if (auto pts = m["point"].as_array()) {
    for (auto& e : *pts) {
      auto* t = e.as_table();
      if (!t) continue;
      Row r;
      r.name = (*t)["name"].value_or(std::string());
      r.index = (int)(*t)["index"].value_or(0LL);
      if (auto v = (*t)["values"].as_table())
        for (auto&& [k, vv] : *v) {
          std::ostringstream o;
          if (vv.is_string()) o << vv.as_string()->get();
          else if (vv.is_floating_point()) o << format_real(vv.as_floating_point()->get());
          else if (vv.is_integer()) o << vv.as_integer()->get();
          else if (vv.is_boolean()) o << (vv.as_boolean()->get() ? "true" : "false");
          r.values.push_back({std::string(k.str()), o.str()});
        }
      const std::string pd = dir + "/points/" + r.name;
      // state from the point's own status file (the manifest may be older)
      toml::table st;
      std::string stext = read_text(pd + "/status.toml");
      if (!stext.empty()) {
        try { st = toml::parse(stext, pd + "/status.toml"); } catch (const toml::parse_error&) {}
      }
      r.state = st["state"].value_or((*t)["state"].value_or(std::string("pending")));
      r.strain = st["strain"].value_or((*t)["strain"].value_or(0.0));
      r.wall_s = st["wall_s"].value_or(NAN);
      r.s_per_strain = st["s_per_strain"].value_or(NAN);
      SimParams p;
      try {
        p = parse_scene(read_text(pd + "/scene.toml"), pd + "/scene.toml", pd, false);
      } catch (const InputError& ex) {
        r.note = std::string("no readable scene: ") + ex.what();
        rows.push_back(r);
        continue;
      }
      r.phi = p.phi;
      r.mode = control_name(p.control);
      r.sigma = p.control == Control::Stress ? p.control_value : NAN;
      r.N = p.N;
      r.dim = p.dim;
      const bool done = r.state == "done";
      const bool jammed = r.state == "jammed" || r.state == "diverged";
      if (!done && !jammed) {
        ++n_unfinished;
        r.note = "not finished (" + r.state + ")";
        rows.push_back(r);
        continue;
      }
      if (jammed) r.note = std::string(r.state == "jammed" ? "shear jammed" : "diverged") + " at strain " + format_real(r.strain);
      if (!exists(pd + "/traj.h5")) {
        r.note += (r.note.empty() ? "" : "; ") + std::string("no trajectory");
        rows.push_back(r);
        continue;
      }
      TrajectoryReader tr(pd + "/traj.h5");
      const auto& sg = tr.observable("strain").value;
      const auto& eta = tr.observable("viscosity").value;
      const auto& gd = tr.observable("shear_rate").value;
      const auto& Z = tr.observable("Z").value;
      std::vector<double> ts, es, gs, zs;
      for (size_t k = 0; k < sg.size() && k < eta.size() && k < gd.size() && k < Z.size(); ++k)
        if (sg[k] >= W - 1e-12) { ts.push_back(sg[k]); es.push_back(eta[k]); gs.push_back(gd[k]); zs.push_back(Z[k]); }
      r.win_from = W;
      r.win_to = sg.empty() ? NAN : sg.back();
      r.n_samples = (int)ts.size();
      if (ts.empty()) {
        ++n_short;
        std::string msg = "the run reached strain " + format_real(sg.empty() ? 0.0 : sg.back()) +
                          ", before the window start " + format_real(W) + ": no steady-state sample";
        if (done)
          msg += "; raise [run] strain in the sweep file above " + format_real(W) +
                 " and rerun `lfdem sweep` (points continue from their checkpoints), or collect "
                 "with --from-strain below " + format_real(sg.empty() ? 0.0 : sg.back());
        r.note += (r.note.empty() ? "" : "; ") + msg;
        std::cerr << "collect: " << r.name << ": " << msg << "\n";
        rows.push_back(r);
        continue;
      }
      r.eta = analysis::block_mean(es);
      r.gdot = analysis::block_mean(gs);
      r.Z = analysis::block_mean(zs);
      auto stn = analysis::stationarity(ts, es);
      r.stationary = stn.tested ? (stn.stationary ? 1 : 0) : -1;
      r.mser_trunc = stn.tested ? stn.mser_truncation : NAN;
      r.trend_z = stn.tested ? stn.trend_z : NAN;
      if (stn.tested && !stn.stationary) {
        ++n_nonstat;
        r.note += (r.note.empty() ? "" : "; ") + std::string("eta_r not stationary over the window: ") + stn.note;
        std::cerr << "collect: warning: " << r.name << ": eta_r is not stationary over strain " << W << " - "
                  << r.win_to << ": " << stn.note << " (run longer or start the window later)\n";
      } else if (!stn.tested) {
        r.note += (r.note.empty() ? "" : "; ") + stn.note;
      }
      if (done) {
        try {
          point_analysis(pd, W, r);
        } catch (const std::exception& ex) {
          r.note += (r.note.empty() ? "" : "; ") + std::string("analysis failed: ") + ex.what();
          std::cerr << "collect: " << r.name << ": analysis failed: " << ex.what() << "\n";
        }
      }
      rows.push_back(r);
    }
  }

  // ---- state diagram (stress control)
  std::vector<analysis::DiagramPoint> dps[4];
  for (int q = 0; q < 4; ++q)
    for (const auto& r : rows) {
      if (!std::isfinite(r.sigma)) continue;
      if (r.state != "done" && r.state != "jammed") continue;
      analysis::DiagramPoint d;
      d.phi = r.phi;
      d.sigma = r.sigma;
      d.eta = r.eta.mean;
      d.eta_sem = r.eta.sem;
      d.gdot = r.gdot.mean;
      d.gdot_sem = r.gdot.sem;
      auto it = r.a.find(std::string("chi_rig_") + kReadings[q]);
      d.chi = it == r.a.end() ? NAN : it->second;
      auto ie = r.a.find(std::string("chi_rig_err_") + kReadings[q]);
      d.chi_err = ie == r.a.end() ? NAN : ie->second;
      d.jammed = r.state == "jammed";
      d.flowing = r.state == "done" && r.n_samples > 0 && std::isfinite(d.eta);
      dps[q].push_back(d);
    }
  analysis::StateDiagram sd[4];
  for (int q = 0; q < 4; ++q) sd[q] = analysis::state_diagram(dps[q], seed);

  // ---- sweep.csv
  auto cols = columns(axes);
  {
    std::ostringstream o;
    for (size_t k = 0; k < cols.size(); ++k) o << (k ? "," : "") << csv_str(cols[k].name);
    o << "\n";
    for (const auto& r : rows) {
      for (size_t k = 0; k < cols.size(); ++k)
        o << (k ? "," : "") << (cols[k].num ? csv_num(cols[k].num(r)) : csv_str(cols[k].text(r)));
      o << "\n";
    }
    write_text_atomic(dir + "/sweep.csv", o.str());
  }
  // ---- sweep_lines.csv
  const auto& base = sd[0];
  {
    std::ostringstream o;
    o << "sigma,phiJ,phiJ_err,A,mp_points,phiJ_upper_jammed,mp_note,dst_phi";
    for (const char* rd : kReadings) o << ",phic_" << rd << ",phic_err_" << rd << ",phic_note_" << rd;
    o << "\n";
    for (size_t k = 0; k < base.sigmas.size(); ++k) {
      const auto& mp = base.phiJ[k];
      o << csv_num(base.sigmas[k]) << "," << csv_num(mp.ok ? mp.phiJ : NAN) << "," << csv_num(mp.ok ? mp.phiJ_err : NAN)
        << "," << csv_num(mp.ok ? mp.A : NAN) << "," << mp.n_points << "," << csv_num(mp.phiJ_upper) << ","
        << csv_str(mp.note) << "," << csv_num(k < base.dst.line_phi.size() ? base.dst.line_phi[k] : NAN);
      for (int q = 0; q < 4; ++q) {
        const auto& pc = sd[q].phic[k];
        o << "," << csv_num(pc.found ? pc.phic : NAN) << "," << csv_num(pc.found ? pc.phic_err : NAN) << ","
          << csv_str(pc.note);
      }
      o << "\n";
    }
    write_text_atomic(dir + "/sweep_lines.csv", o.str());
  }
  // ---- sweep.h5
  {
    const std::string out = dir + "/sweep.h5", tmp = out + ".tmp";
    h5::quiet_errors();
    {
      hid_t f = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
      if (f < 0) throw InputError(tmp + ": cannot create");
      h5::Id F(f);
      h5::write_string_attr(F, "creator", "lfdem sweep collect");
      h5::write_string_attr(F, "sweep_dir", dir);
      h5::write_double_attr(F, "from_strain", W);
      h5::write_double_attr(F, "strain", strain_target);
      h5::Id P(H5Gcreate2(F, "points", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
      for (const auto& c : cols) {
        if (c.num) {
          std::vector<double> v;
          for (const auto& r : rows) v.push_back(c.num(r));
          h5::write_vector(P, c.name, v);
          h5::Id d(H5Dopen2(P, c.name.c_str(), H5P_DEFAULT));
          h5::write_string_attr(d, "description", c.doc);
        } else {
          std::vector<std::string> v;
          for (const auto& r : rows) v.push_back(c.text(r));
          string_list_attr(P, c.name, v);
        }
      }
      h5::Id S(H5Gcreate2(F, "state_diagram", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
      h5::write_string_attr(S, "description",
                            "per stress: phiJ (Maron-Pierce fit of eta_r^-1/2 vs phi, parametric-bootstrap error), "
                            "phiJ_upper_jammed (smallest shear-jammed phi), dst_phi (smallest phi with "
                            "d<gammadot>/dsigma < 0), phic_<reading> (vertex of the parabola through the 3 largest "
                            "chi_rig; NaN = no peak in range, see phic_note_<reading>)");
      std::vector<double> sig = base.sigmas, pj, pje, A, mpn, pju, dst;
      std::vector<std::string> mpnote;
      for (size_t k = 0; k < base.sigmas.size(); ++k) {
        const auto& mp = base.phiJ[k];
        pj.push_back(mp.ok ? mp.phiJ : NAN);
        pje.push_back(mp.ok ? mp.phiJ_err : NAN);
        A.push_back(mp.ok ? mp.A : NAN);
        mpn.push_back(mp.n_points);
        pju.push_back(mp.phiJ_upper);
        mpnote.push_back(mp.note);
        dst.push_back(k < base.dst.line_phi.size() ? base.dst.line_phi[k] : NAN);
      }
      h5::write_vector(S, "sigma", sig);
      h5::write_vector(S, "phiJ", pj);
      h5::write_vector(S, "phiJ_err", pje);
      h5::write_vector(S, "A", A);
      h5::write_vector(S, "mp_points", mpn);
      h5::write_vector(S, "phiJ_upper_jammed", pju);
      h5::write_vector(S, "dst_phi", dst);
      string_list_attr(S, "mp_note", mpnote);
      for (int q = 0; q < 4; ++q) {
        std::vector<double> pc, pce, found, share;
        std::vector<std::string> note;
        for (const auto& x : sd[q].phic) {
          pc.push_back(x.found ? x.phic : NAN);
          pce.push_back(x.found ? x.phic_err : NAN);
          found.push_back(x.found ? 1 : 0);
          share.push_back(x.boot_share);
          note.push_back(x.note);
        }
        std::string rd = kReadings[q];
        h5::write_vector(S, "phic_" + rd, pc);
        h5::write_vector(S, "phic_err_" + rd, pce);
        h5::write_vector(S, "phic_found_" + rd, found);
        h5::write_vector(S, "phic_boot_share_" + rd, share);
        string_list_attr(S, "phic_note_" + rd, note);
      }
      h5::Id D(H5Gcreate2(F, "dst", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
      h5::write_vector(D, "phi", base.dst.phis);
      h5::write_vector(D, "onset_sigma", base.dst.onset_sigma);
      h5::write_string_attr(D, "description",
                            "per phi: the first sigma at which <gammadot> decreases towards the next stress "
                            "(NaN: no decrease at that phi)");
    }
    if (std::rename(tmp.c_str(), out.c_str()) != 0) throw InputError(out + ": cannot write");
  }

  // ---- report
  std::printf("lfdem sweep collect %s: %zu state points (%d unfinished), window strain >= %g\n", dir.c_str(),
              rows.size(), n_unfinished, W);
  for (size_t k = 0; k < base.sigmas.size(); ++k) {
    const auto& mp = base.phiJ[k];
    std::printf("  sigma/sigma0 = %g: phi_J = ", base.sigmas[k]);
    if (mp.ok) std::printf("%.4f +- %.4f (%d points)", mp.phiJ, mp.phiJ_err, mp.n_points);
    else std::printf("- (%s)", mp.note.c_str());
    if (std::isfinite(mp.phiJ_upper)) std::printf(", jammed from phi = %g", mp.phiJ_upper);
    double dp = k < base.dst.line_phi.size() ? base.dst.line_phi[k] : NAN;
    if (std::isfinite(dp)) std::printf("; DST from phi = %g", dp);
    else std::printf("; no DST onset found");
    std::printf("\n");
    for (int q = 0; q < 4; ++q) {
      const auto& pc = sd[q].phic[k];
      if (pc.found)
        std::printf("      phi_c[%-12s] = %.4f +- %.4f  (%s)\n", kReadings[q], pc.phic, pc.phic_err, pc.note.c_str());
      else
        std::printf("      phi_c[%-12s]: %s\n", kReadings[q], pc.note.c_str());
    }
  }
  if (n_short) std::printf("  %d point(s) ended before the window: see the notes in sweep.csv\n", n_short);
  if (n_nonstat) std::printf("  %d point(s) not stationary over the window: see the notes in sweep.csv\n", n_nonstat);
  std::printf("  wrote %s/sweep.csv, %s/sweep_lines.csv, %s/sweep.h5\n", dir.c_str(), dir.c_str(), dir.c_str());
  return 0;
}

}  // namespace lfdem
