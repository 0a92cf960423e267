#include "analysis/cli.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <string>

#include "analysis/case_format.hpp"
#include "analysis/frame_analysis.hpp"
#include "analysis/h5_io.hpp"

namespace lfdem::analysis {

namespace {
bool parse_double(const char* s, double& v) {
  char* end = nullptr;
  v = std::strtod(s, &end);
  return end && *end == 0 && end != s && std::isfinite(v);
}
void analyze_usage(std::ostream& os) {
  os << "usage: lfdem analyze TRAJ.h5 [-o ANALYSIS.h5] [--from-strain G] [--rmax R] [--dr DR]\n"
        "                     [--inside member|interior|allnbr_rigid|isolated] [--no-correlations]\n"
        "  Contact-network and motion analysis of the frames with strain >= G of a trajectory.\n"
        "  G: default the run's steady-state window, [run].sample_from of its scene (2 unless the\n"
        "  scene says otherwise), the same window as the run summary and `lfdem sweep collect`.\n"
        "  Prints a summary on stdout (Z, Z_net, rigid clusters: m_rig of every reading, chi_rig,\n"
        "  N_C; k-percolation; r0; omega statistics). With -o, writes ANALYSIS.h5 (no file without\n"
        "  -o): per-frame results, summary attributes, cluster sizes and rotations, correlations,\n"
        "  PDFs, per-frame rigid labels (layout: docs/interfaces.md).\n"
        "  R, DR in units of the smallest radius a_s (default: R = half the box, DR = 0.1).\n"
        "  m_rig readings (docs/rigidity-format.md): member = every particle of a rigid cluster, the\n"
        "  default of every output (/summary@m_rig, plots) and the reading whose counts match the\n"
        "  paper's; interior, allnbr_rigid (alias allnbr), isolated are stricter. --inside picks the\n"
        "  'inside rigid clusters' population of the PDFs and C_omega(r, theta) (default member).\n";
}
}  // namespace

int analyze_main(int argc, char** argv) {
  std::string in, out;
  AnalysisOptions opt;
  bool from_given = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto need = [&](const char* what) -> const char* {
      if (i + 1 >= argc) { std::cerr << "lfdem analyze: " << a << " needs " << what << "\n"; return nullptr; }
      return argv[++i];
    };
    if (a == "-h" || a == "--help") { analyze_usage(std::cout); return 0; }
    else if (a == "-o" || a == "--output") { const char* v = need("a file name"); if (!v) return 2; out = v; }
    else if (a == "--from-strain" || a == "--rmax" || a == "--dr") {
      const char* v = need("a number");
      double x;
      if (!v) return 2;
      if (!parse_double(v, x)) { std::cerr << "lfdem analyze: " << a << ": not a number: " << v << "\n"; return 2; }
      if (a == "--from-strain") { opt.from_strain = x; from_given = true; }
      else if (a == "--rmax") opt.rmax = x;
      else {
        if (!(x > 0)) { std::cerr << "lfdem analyze: --dr must be > 0\n"; return 2; }
        opt.dr = x;
      }
    } else if (a == "--inside") {
      const char* v = need("a reading");
      if (!v) return 2;
      std::string s = v;
      if (s == "member") opt.inside = RigidReading::member;
      else if (s == "interior") opt.inside = RigidReading::interior;
      else if (s == "allnbr_rigid" || s == "allnbr") opt.inside = RigidReading::allnbr;
      else if (s == "isolated") opt.inside = RigidReading::isolated;
      else { std::cerr << "lfdem analyze: unknown --inside reading '" << s << "'\n"; return 2; }
    } else if (a == "--no-correlations") opt.correlations = false;
    else if (!a.empty() && a[0] == '-') { std::cerr << "lfdem analyze: unknown option " << a << "\n"; analyze_usage(std::cerr); return 2; }
    else if (in.empty()) in = a;
    else { std::cerr << "lfdem analyze: more than one input file\n"; return 2; }
  }
  if (in.empty()) { analyze_usage(std::cerr); return 2; }
  if (!from_given) opt.from_strain = trajectory_window_start(in, opt.from_strain);
  try {
    TrajectoryReader rd(in);
    rd.warn_if_damaged();
    TrajectoryAnalysis ta(opt);
    int used = 0;
    for (int t = 0; t < rd.n_frames(); ++t) {
      if (rd.frame_strains()[t] < opt.from_strain) continue;
      used += ta.add(rd.frame(t));
    }
    auto s = ta.summary();
    std::printf("lfdem analyze %s: %d-D, N = %d, %d of %d frames with strain >= %g\n", in.c_str(), rd.dim(),
                rd.n(), used, rd.n_frames(), opt.from_strain);
    if (used == 0) {
      double last = rd.n_frames() ? rd.frame_strains().back() : 0.0;
      std::fprintf(stderr,
                   "lfdem analyze: %s: no frame with strain >= %g (%s); its frames span strain %g to %g: "
                   "analyse an earlier window with --from-strain (e.g. --from-strain %g), or run longer\n",
                   in.c_str(), opt.from_strain, from_given ? "--from-strain" : "the run's [run].sample_from",
                   rd.n_frames() ? rd.frame_strains().front() : 0.0, last, 0.5 * last);
      return 1;
    }
    std::printf("  <Z> = %.4f   <Z_net> = %.4f   sliding fraction = %.4f\n", s.Z, s.Z_net, s.sliding_fraction);
    if (s.rigidity) {
      std::printf("  rigid clusters ((3,3) pebble game): <N_C> = %.2f, <largest> = %.1f\n", s.N_C, s.largest_cluster);
      for (int q = 0; q < 4; ++q)
        std::printf("    m_rig[%-12s] = %.4f  (std %.4f)  chi_rig = %.4f%s\n", reading_name((RigidReading)q), s.m_rig[q],
                    s.m_rig_std[q], s.chi_rig[q], q == (int)kDefaultReading ? "   <- default reading (the paper's)" : "");
    } else {
      std::printf("  rigid clusters: the (3,3) pebble game does not apply in 3D (k-neighbour clusters only)\n");
    }
    for (size_t k = 0; k < s.ks.size(); ++k)
      std::printf("  k>=%d: f_perc = %.3f (x %.3f, z %.3f%s), f_extent_spanning = %.3f\n", s.ks[k], s.f_perc[k],
                  s.f_perc_dir[k][0], s.f_perc_dir[k][s.dim == 3 ? 2 : 1],
                  s.dim == 3 ? (", y " + std::to_string(s.f_perc_dir[k][1])).c_str() : "", s.f_extent[k]);
    if (opt.correlations)
      std::printf("  r0(C_vx) = %.3f   r0(C_vz) = %.3f   C_omega(near contact) = %.4f   [lengths in simulation units]\n",
                  s.r0_vx, s.r0_vz, s.C_omega_near);
    std::printf("  std(omega~) = %.5g   excess kurtosis = %.4f   std(omega') = %.5g\n", s.omega_std, s.omega_kurtosis,
                s.omega_prime_std);
    if (!out.empty()) {
      write_analysis_h5(out, ta, in);
      std::printf("  wrote %s\n", out.c_str());
    }
  } catch (const std::exception& e) {
    std::cerr << "lfdem analyze: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

int rigidity_main(int argc, char** argv) {
  std::string in;
  bool json = false, check = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--json") json = true;
    else if (a == "--check") check = true;
    else if (a == "-h" || a == "--help") {
      std::cout << "usage: lfdem rigidity NETWORK.txt [--json] [--check]\n"
                   "  (3,3) pebble game and k-neighbour clusters (k = 2,3,4) of a 2D contact network in the\n"
                   "  plain-text format of docs/rigidity-format.md (N, M, C i j t records; optional BOX, X);\n"
                   "  prints rank, redundant constraints, rigid clusters with every m_rig reading\n"
                   "  (member, interior, allnbr_rigid, isolated), k-clusters and their winding.\n"
                   "  --check: also compare with the file's EXP/KNB lines (exit 1 on a mismatch).\n";
      return 0;
    } else if (!a.empty() && a[0] == '-') { std::cerr << "lfdem rigidity: unknown option " << a << "\n"; return 2; }
    else if (in.empty()) in = a;
    else { std::cerr << "lfdem rigidity: more than one input file\n"; return 2; }
  }
  if (in.empty()) { std::cerr << "usage: lfdem rigidity NETWORK.txt [--json] [--check]\n"; return 2; }
  try {
    RigidityCase c = read_rigidity_case(in);
    RigidityReport r = rigidity_report(c.net);
    std::cout << (json ? report_json(r) : report_text(r));
    if (check) {
      auto bad = compare_with_expected(c, r);
      for (const auto& b : bad) std::cerr << "MISMATCH " << b << "\n";
      if (!bad.empty()) return 1;
      std::cerr << "all expected values match\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "lfdem rigidity: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace lfdem::analysis
