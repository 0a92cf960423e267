// Sweeps: scene overrides (--set), the statistics and state-diagram fits of `sweep collect`, and
// `lfdem sweep` end to end through the binary: a sweep killed with SIGKILL and resumed gives
// bitwise the trajectories of an uninterrupted one; a changed base scene is refused; collect
// works on a partial sweep.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/state_diagram.hpp"
#include "analysis/statistics.hpp"
#include "src/core/errors.hpp"
#include "src/scene.hpp"
#include "tests/test_paths.hpp"
#include "tests/test_run_util.hpp"

using Catch::Approx;
using Catch::Matchers::ContainsSubstring;
using Catch::Matchers::StartsWith;
using namespace lfdem_test;

namespace {

std::string tmp_dir() { return scratch_dir("sweep"); }
std::string slurp(const std::string& p) { return read_file(p); }
std::string error_of(const std::vector<std::string>& overrides, const std::string& text = "") {
  try {
    lfdem::parse_scene(text, "s.toml", "", true, overrides);
  } catch (const lfdem::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("scene overrides: --set section.key=value, validated like the file", "[io][sweep]") {
  lfdem::SimParams p = lfdem::parse_scene("[system]\nphi = 0.7\n", "s.toml", "", true,
                                          {"system.phi=0.74", "control.mode=rate", "control.value=2",
                                           "[contacts].mu=1", "hydrodynamics.lubrication=\"normal\""});
  CHECK(p.phi == 0.74);
  CHECK(p.control == lfdem::Control::Rate);
  CHECK(p.control_value == 2.0);
  CHECK(p.mu == 1.0);
  CHECK(p.lubrication == lfdem::LubModel::Normal);
  // later overrides win, and the file's value is replaced
  CHECK(lfdem::parse_scene("[system]\nN = 10\n", "s.toml", "", true, {"system.N=20", "system.N=30"}).N == 30);

  CHECK_THAT(error_of({"system.phy=0.7"}), StartsWith("--set system.phy=0.7: unknown key 'phy' in [system]") &&
                                               ContainsSubstring("did you mean 'phi'"));
  CHECK_THAT(error_of({"sistem.phi=0.7"}), StartsWith("--set sistem.phi=0.7: unknown section [sistem]") &&
                                               ContainsSubstring("did you mean [system]"));
  CHECK_THAT(error_of({"system.phi=1.5"}), StartsWith("--set system.phi=1.5: [system].phi = 1.5 is out of range"));
  CHECK_THAT(error_of({"system.N=many"}), StartsWith("--set system.N=many: [system].N must be an integer"));
  CHECK_THAT(error_of({"control.mode=fast"}), ContainsSubstring("is not one of \"stress\", \"rate\""));
  CHECK_THAT(error_of({"phi=0.7"}), ContainsSubstring("expected section.key=value"));
  CHECK_THAT(error_of({"system.phi="}), ContainsSubstring("no value"));
  // a cross-key problem caused by an override names the override
  CHECK_THAT(error_of({"integration.dt_min=5"}, "[integration]\ndt_max = 1.0\n"),
             StartsWith("--set integration.dt_min=5: [integration].dt_min = 5.0 exceeds dt_max"));
  // lfdem_compat set by --set conflicts with an explicit switch of the file
  CHECK_THAT(error_of({"conventions.lfdem_compat=true"}, "[conventions]\nym_in_su = false\n"),
             ContainsSubstring("contradicts [conventions].lfdem_compat = true"));
}

TEST_CASE("block mean, stationarity and chi bootstrap", "[analysis][sweep]") {
  using namespace lfdem::analysis;
  // block error of white noise ~ sigma / sqrt(n)
  Rng r(7);
  std::vector<double> x(4000), t(4000);
  for (size_t i = 0; i < x.size(); ++i) { x[i] = 3 + r.normal(); t[i] = 2.0 + 0.001 * (double)i; }
  MeanErr m = block_mean(x);
  CHECK(m.blocks == 10);
  CHECK(m.mean == Approx(3).margin(0.06));
  CHECK(m.sem == Approx(1 / std::sqrt(4000.0)).epsilon(0.6));
  CHECK(std::isnan(block_mean({1, 2, 3}).sem));
  // white noise is stationary; a drift of 10 standard errors per window is not; a transient
  // over the first half is caught by MSER
  Stationarity s0 = stationarity(t, x);
  CHECK(s0.tested);
  CHECK(s0.stationary);
  std::vector<double> drift(x), trans(x);
  for (size_t i = 0; i < x.size(); ++i) {
    drift[i] += 0.5 * (t[i] - 2.0);
    trans[i] += i < 2000 ? 5.0 * (1.0 - (double)i / 2000) : 0.0;
  }
  Stationarity s1 = stationarity(t, drift);
  CHECK_FALSE(s1.stationary);
  CHECK(s1.trend_z > 3.36);
  CHECK_THAT(s1.note, ContainsSubstring("drift"));
  Stationarity s2 = stationarity(t, trans);
  CHECK_FALSE(s2.stationary);
  CHECK(s2.mser_fraction > 0.25);
  CHECK_THAT(s2.note, ContainsSubstring("MSER"));
  CHECK_FALSE(stationarity({1, 2, 3}, {1, 2, 3}).tested);
  // chi = N var(m); bootstrap error ~ chi sqrt(2/n) for Gaussian m
  std::vector<double> mr(400);
  for (auto& v : mr) v = 0.2 + 0.05 * r.normal();
  ChiBoot cb = chi_bootstrap(mr, 2000);
  double mu = 0, q = 0;
  for (double v : mr) mu += v / 400;
  for (double v : mr) q += (v - mu) * (v - mu) / 400;
  CHECK(cb.chi == Approx(2000 * q).epsilon(1e-12));
  CHECK(cb.err == Approx(cb.chi * std::sqrt(2.0 / 400)).epsilon(0.4));
  CHECK(chi_bootstrap(mr, 2000, 200, 3).err == chi_bootstrap(mr, 2000, 200, 3).err);  // deterministic
}

TEST_CASE("state diagram: Maron-Pierce phi_J, chi_rig peak or no peak, DST onset", "[analysis][sweep]") {
  using namespace lfdem::analysis;
  auto pt = [](double phi, double sigma, double eta, double sem, double gdot, double chi, double chi_err) {
    DiagramPoint d;
    d.phi = phi; d.sigma = sigma; d.eta = eta; d.eta_sem = sem; d.gdot = gdot; d.chi = chi; d.chi_err = chi_err;
    return d;
  };
  // exact Maron-Pierce data: phi_J and A recovered; 1 % errors give a small phi_J error
  std::vector<DiagramPoint> mp;
  for (double phi : {0.70, 0.72, 0.74, 0.76}) {
    double eta = 2.0 * std::pow(1 - phi / 0.8, -2);
    mp.push_back(pt(phi, 100, eta, 0.01 * eta, 100 / eta, NAN, NAN));
  }
  MaronPierceFit f = maron_pierce_fit(mp);
  REQUIRE(f.ok);
  CHECK(f.phiJ == Approx(0.8).epsilon(1e-10));
  CHECK(f.A == Approx(2.0).epsilon(1e-8));
  CHECK(f.phiJ_err > 0);
  CHECK(f.phiJ_err < 0.005);
  // a jammed point is not fitted and bounds phi_J
  auto jam = pt(0.79, 100, NAN, NAN, NAN, NAN, NAN);
  jam.flowing = false;
  jam.jammed = true;
  mp.push_back(jam);
  MaronPierceFit fj = maron_pierce_fit(mp);
  CHECK(fj.n_points == 4);
  CHECK(fj.phiJ_upper == 0.79);
  CHECK(fj.phiJ == Approx(0.8).epsilon(1e-10));

  // chi_rig: monotone in phi -> no peak in range; interior peak -> vertex of the parabola
  std::vector<DiagramPoint> mono, peak;
  for (double phi : {0.72, 0.73, 0.74, 0.75, 0.76}) {
    mono.push_back(pt(phi, 100, 1, 0, 1, 10 + 100 * (phi - 0.72), 1));
    peak.push_back(pt(phi, 100, 1, 0, 1, 50 - 1e5 * (phi - 0.746) * (phi - 0.746), 0.5));
  }
  ChiPeakFit c0 = chi_peak_fit(mono);
  CHECK_FALSE(c0.found);
  CHECK_THAT(c0.note, StartsWith("no peak in range") && ContainsSubstring("largest phi"));
  ChiPeakFit c1 = chi_peak_fit(peak);
  REQUIRE(c1.found);
  CHECK(c1.phic == Approx(0.746).epsilon(1e-9));
  CHECK(c1.phic_err > 0);
  CHECK(c1.phic_err < 0.002);
  CHECK(c1.boot_share > 0.9);
  // the largest at the smallest phi: no peak either
  std::vector<DiagramPoint> down(mono);
  for (auto& d : down) d.chi = 100 - d.chi;
  CHECK_FALSE(chi_peak_fit(down).found);

  // DST: at phi 0.74 <gammadot> falls from sigma 5 to 10; at 0.72 it never falls
  std::vector<DiagramPoint> fl;
  for (double sg : {1.0, 5.0, 10.0, 20.0}) {
    fl.push_back(pt(0.72, sg, 1, 0, sg / 10, NAN, NAN));
    fl.push_back(pt(0.74, sg, 1, 0, sg == 10.0 ? 0.2 : sg / 20, NAN, NAN));
  }
  DstResult d = dst_onset(fl);
  REQUIRE(d.phis.size() == 2);
  CHECK(std::isnan(d.onset_sigma[0]));
  CHECK(d.onset_sigma[1] == 5.0);  // gdot(5) = 0.25 > gdot(10) = 0.2
  REQUIRE(d.sigmas.size() == 4);
  CHECK(d.line_phi[1] == 0.74);    // at sigma 5 the smallest phi with a negative slope
  CHECK(std::isnan(d.line_phi[0]));
}

#ifdef LFDEM_BINARY
namespace {

// A 4-point sweep of a tiny 2D system; runs of ~1 s each.
std::string write_sweep(const std::string& dir, double mu = 1.0) {
  ::mkdir(dir.c_str(), 0755);
  std::ofstream(dir + "/base.toml") << "[system]\ndimension = 2\nN = 40\nphi = 0.6\nseed = 3\n"
                                       "[control]\nmode = \"stress\"\nvalue = 10.0\n"
                                       "[contacts]\nmu = " << mu << "\n"
                                       "[output]\ndata_every = 0.0005\nframe_every = 0.002\ncheckpoint_every = 0.004\n";
  std::ofstream(dir + "/sweep.toml") << "base = \"base.toml\"\n"
                                        "[axes]\n\"system.phi\" = [0.60, 0.65]\n\"control.value\" = [5.0, 10.0]\n"
                                        "[run]\nstrain = 0.024\n[analysis]\nfrom_strain = 0.008\n";
  return dir + "/sweep.toml";
}
const char* kPoints[4] = {"phi0.6_value5", "phi0.6_value10", "phi0.65_value5", "phi0.65_value10"};

// wait until some point is running and has written a periodic checkpoint
bool wait_progress(const std::string& dir, double seconds) {
  for (int k = 0; k < (int)(seconds * 100); ++k) {
    for (const char* p : kPoints) {
      std::string d = dir + "/points/" + p;
      if (exists(d + "/traj.ckpt.h5") && slurp(d + "/progress.toml").find("running") != std::string::npos) return true;
    }
    ::usleep(10000);
  }
  return false;
}

}  // namespace

TEST_CASE("lfdem sweep: resume after SIGKILL is bitwise the uninterrupted sweep; changed base refused; partial collect",
          "[io][sweep]") {
  const std::string root = tmp_dir();
  std::string err;
  // uninterrupted reference
  std::string sa = write_sweep(root + "/a");
  REQUIRE(run_binary({"sweep", sa, "-d", root + "/a/out", "-j", "2", "--threads", "1", "--progress-lines"}, err) == 0);
  INFO(err);
  for (const char* p : kPoints) {
    std::string st = slurp(root + "/a/out/points/" + p + "/status.toml");
    CHECK_THAT(st, ContainsSubstring("state = 'done'") || ContainsSubstring("state = \"done\""));
    CHECK(exists(root + "/a/out/points/" + std::string(p) + "/analysis.h5"));
  }
  CHECK_THAT(slurp(root + "/a/out/manifest.toml"), ContainsSubstring("points_finished = 4"));
  // a second invocation finds nothing to do
  REQUIRE(run_binary({"sweep", sa, "-d", root + "/a/out"}, err) == 0);
  CHECK_THAT(err, ContainsSubstring("every state point"));

  // the same sweep, its whole process group killed with SIGKILL while points run
  // (and once interrupted with SIGINT, as Ctrl-C does: every running point checkpoints)
  for (int variant = 0; variant < 3; ++variant) {
    {
      INFO((variant == 0 ? "SIGKILL of the process group" : variant == 1 ? "SIGKILL of the sweep process only" : "SIGINT"));
      std::string d = root + (variant == 0 ? "/b" : variant == 1 ? "/c" : "/e");
      std::string sb = write_sweep(d);
      pid_t pid = ::fork();
      REQUIRE(pid >= 0);
      if (pid == 0) {
        ::setpgid(0, 0);
        int devnull = ::open("/dev/null", O_WRONLY);
        ::dup2(devnull, 1);
        ::dup2(devnull, 2);
        ::setenv("OMP_PROC_BIND", "false", 1);
        std::string bin = lfdem_test::lfdem_binary();
        std::vector<std::string> args = {bin, "sweep", sb, "-d", d + "/out", "-j", "2", "--threads", "1"};
        std::vector<char*> av;
        for (auto& a : args) av.push_back(&a[0]);
        av.push_back(nullptr);
        ::execv(bin.c_str(), av.data());
        ::_exit(127);
      }
      ::setpgid(pid, pid);
      REQUIRE(wait_progress(d + "/out", 60));
      ::kill(variant == 0 ? -pid : pid, variant == 2 ? SIGINT : SIGKILL);
      int st = 0;
      ::waitpid(pid, &st, 0);
      if (variant == 2) {
        REQUIRE(WIFEXITED(st));
        CHECK(WEXITSTATUS(st) == 130);
        int interrupted = 0;
        for (const char* p : kPoints)
          interrupted += slurp(d + "/out/points/" + p + "/status.toml").find("interrupted") != std::string::npos;
        CHECK(interrupted >= 1);
        // a resume whose run fails before it writes its status (here: a damaged checkpoint)
        // is a failure naming the cause, not the interruption the previous run's
        // progress file still records; with the checkpoint restored it continues
        std::string victim;
        for (const char* p : kPoints)
          if (victim.empty() && slurp(d + "/out/points/" + p + "/status.toml").find("interrupted") != std::string::npos)
            victim = p;
        REQUIRE(!victim.empty());
        const std::string ck = d + "/out/points/" + victim + "/traj.ckpt.h5";
        const std::string good = slurp(ck);
        REQUIRE(!good.empty());
        std::ofstream(ck, std::ios::binary | std::ios::trunc) << "not an HDF5 file";
        CHECK(run_binary({"sweep", sb, "-d", d + "/out", "-j", "2", "--threads", "1", "--progress-lines"}, err) != 0);
        const std::string vs = slurp(d + "/out/points/" + victim + "/status.toml");
        CHECK_THAT(vs, ContainsSubstring("state = 'failed'"));
        CHECK_THAT(vs, ContainsSubstring("traj.ckpt.h5"));
        std::ofstream(ck, std::ios::binary | std::ios::trunc) << good;
      } else {
        REQUIRE(WIFSIGNALED(st));
      }
      ::usleep(300000);
      // collect on the partial sweep lists every point, the unfinished ones as such
      REQUIRE(run_binary({"sweep", "collect", d + "/out"}, err) == 0);
      std::string csv = slurp(d + "/out/sweep.csv");
      for (const char* p : kPoints) CHECK_THAT(csv, ContainsSubstring(p));
      CHECK_THAT(csv, ContainsSubstring("not finished"));
      // resume (waits for points still finishing their checkpoint after the parent died)
      REQUIRE(run_binary({"sweep", sb, "-d", d + "/out", "-j", "2", "--threads", "1", "--progress-lines"}, err) == 0);
      for (const char* p : kPoints) {
        INFO(p);
        require_same_trajectory(root + "/a/out/points/" + p + "/traj.h5", d + "/out/points/" + p + "/traj.h5");
      }
    }
  }

  // a changed base scene is refused, naming the difference
  write_sweep(root + "/a", 2.0);
  CHECK(run_binary({"sweep", sa, "-d", root + "/a/out"}, err) == 2);
  CHECK_THAT(err, ContainsSubstring("different base scene") && ContainsSubstring("mu") &&
                      ContainsSubstring("2.0 now"));
  write_sweep(root + "/a", 1.0);
  // a folder made by an older lfdem, whose scenes lack a key added since (here [output]
  // stress_parts), resumes: keys are compared by value, a missing key by its default
  {
    const std::string idf = root + "/a/out/base_scene.toml";
    std::string t = slurp(idf);
    const std::string key = "stress_parts = \"per_force\"\n";
    const auto at = t.find(key);
    REQUIRE(at != std::string::npos);
    t.erase(at, key.size());
    // ... and one made with another ic0_chunk (how IC(0) is split over threads, not physics)
    // (the identity leaves the key out; a folder of session 9 or before has it)
    CHECK(t.find("ic0_chunk") == std::string::npos);
    const auto ca = t.find("[solver]\n");
    REQUIRE(ca != std::string::npos);
    t.insert(ca + 9, "ic0_chunk = 16384\n");
    std::ofstream(idf) << t;
    err.clear();
    CHECK(run_binary({"sweep", sa, "-d", root + "/a/out"}, err) == 0);
    CHECK_THAT(err, ContainsSubstring("every state point"));
    CHECK_THAT(err, !ContainsSubstring("different base scene"));
  }

  // --status only reads: a point scene in an older lfdem's words (without a key added since) is
  // left byte for byte, by --status and by a run alike (an older binary may still be running the
  // folder), and --status of a folder not made yet creates nothing
  {
    const std::string sf = root + "/a/out/points/" + std::string(kPoints[0]) + "/scene.toml";
    std::string t = slurp(sf);
    const std::string key = "stress_parts = \"per_force\"\n";
    const auto at = t.find(key);
    REQUIRE(at != std::string::npos);
    t.erase(at, key.size());
    std::ofstream(sf) << t;
    ::unlink((root + "/a/out/manifest.toml").c_str());
    std::string out = run_binary_stdout({"sweep", sa, "-d", root + "/a/out", "--status"}, err);
    CHECK_THAT(out, ContainsSubstring("4 of 4 state points finished"));
    CHECK(slurp(sf) == t);
    CHECK(!exists(root + "/a/out/manifest.toml"));
    REQUIRE(run_binary({"sweep", sa, "-d", root + "/a/out"}, err) == 0);
    CHECK(slurp(sf) == t);
    out = run_binary_stdout({"sweep", sa, "-d", root + "/a/none", "--status"}, err);
    CHECK_THAT(out, ContainsSubstring("0 of 4 state points finished") && ContainsSubstring("pending"));
    CHECK(!exists(root + "/a/none"));
  }

  // collect of the finished sweep: one row per point, the window and the lines
  REQUIRE(run_binary({"sweep", "collect", root + "/a/out"}, err) == 0);
  std::string csv = slurp(root + "/a/out/sweep.csv");
  std::istringstream in(csv);
  std::string header, line;
  std::getline(in, header);
  int rows = 0;
  while (std::getline(in, line)) rows += !line.empty();
  CHECK(rows == 4);
  for (const char* c : {"eta_r", "eta_r_sem", "gammadot", "stationary", "Z_net", "m_rig_member", "chi_rig_err_interior",
                        "f_perc_k3", "r0_vx", "omega_kurtosis", "C_omega_near", "s_per_strain",
                        "m_rig_sem_member", "m_rig_sem_interior", "N_C_sem"})
    CHECK_THAT(header, ContainsSubstring(c));
  CHECK(exists(root + "/a/out/sweep.h5"));
  CHECK_THAT(slurp(root + "/a/out/sweep_lines.csv"), StartsWith("sigma,phiJ"));

  // lfdem analyze takes the run's window ([run].sample_from = the sweep's from_strain) by default
  {
    std::string cmd = std::string("OMP_PROC_BIND=false ") + lfdem_test::lfdem_binary() + " analyze " + root +
                      "/a/out/points/phi0.6_value5/traj.h5 2>&1";
    FILE* f = ::popen(cmd.c_str(), "r");
    REQUIRE(f);
    std::string out;
    char buf[512];
    while (std::fgets(buf, sizeof buf, f)) out += buf;
    CHECK(::pclose(f) == 0);
    CHECK_THAT(out, ContainsSubstring("frames with strain >= 0.008"));
    cmd = std::string("OMP_PROC_BIND=false ") + lfdem_test::lfdem_binary() + " analyze " + root +
          "/a/out/points/phi0.6_value5/traj.h5 --from-strain 5 2>&1";
    f = ::popen(cmd.c_str(), "r");
    REQUIRE(f);
    out.clear();
    while (std::fgets(buf, sizeof buf, f)) out += buf;
    CHECK(::pclose(f) != 0);
    CHECK_THAT(out, ContainsSubstring("no frame with strain >= 5") && ContainsSubstring("frames span strain 0 to 0.024") &&
                        ContainsSubstring("--from-strain"));
  }

  // a sweep whose window starts after its end is refused with the fix
  std::ofstream(root + "/a/short.toml") << "base = \"base.toml\"\n[axes]\n\"system.phi\" = [0.6]\n[run]\nstrain = 1.0\n";
  CHECK(run_binary({"sweep", root + "/a/short.toml"}, err) == 2);
  CHECK_THAT(err, ContainsSubstring("from_strain = 2.0 is not below [run] strain = 1.0") &&
                      ContainsSubstring("raise [run] strain"));

  // overrides through the binary: lfdem scene --set -o, lfdem run --set with a bad key
  REQUIRE(run_binary({"scene", root + "/a/base.toml", "--set", "system.phi=0.62", "-o", root + "/a/x.toml"}, err) == 0);
  CHECK(lfdem::load_scene_file(root + "/a/x.toml").phi == 0.62);
  CHECK(run_binary({"run", root + "/a/base.toml", "--set", "system.phy=0.6", "-o", root + "/a/x.h5"}, err) == 2);
  CHECK_THAT(err, ContainsSubstring("--set system.phy=0.6: unknown key 'phy'"));
}
#endif
