// The run loop of `lfdem run` (see run.hpp).
#include "src/run.hpp"

#include <Kokkos_Core.hpp>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>

#include "src/checkpoint.hpp"
#include "src/convert.hpp"
#include "src/errors.hpp"
#include "src/h5md.hpp"
#include "src/progress.hpp"
#include "src/scene.hpp"
#include "src/simulation.hpp"
#include "src/xdmf.hpp"

namespace lfdem {
std::string program_version();
std::string kokkos_configuration_summary();

namespace {

volatile sig_atomic_t g_signal = 0;
extern "C" void on_signal(int s) { g_signal = s; }

struct SignalGuard {
  struct sigaction old_int {}, old_term {};
  SignalGuard() {
    g_signal = 0;
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
  }
  ~SignalGuard() {
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
  }
};

bool file_exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

std::string stem(const std::string& path) {
  auto s = path.find_last_of('/');
  std::string b = s == std::string::npos ? path : path.substr(s + 1);
  auto d = b.find_last_of('.');
  return d == std::string::npos || d == 0 ? b : b.substr(0, d);
}

// Schedule of one output kind: next index k, target k * every.
struct Cadence {
  double every = 0;  // <= 0: off
  long long k = 1;
  double target() const { return every > 0 ? (double)k * every : INFINITY; }
  double tol() const { return 1e-9 * every; }
  bool due(double s) const { return every > 0 && s >= target() - tol(); }
  void advance(double s) {
    long long n = (long long)std::floor((s + tol()) / every) + 1;
    k = std::max(k + 1, n);
  }
};

// The --status-file of a run (see RunOptions): written to PATH.tmp, then renamed.
struct StatusFile {
  std::string path;
  std::chrono::steady_clock::time_point last{};
  void write(const std::string& state, double strain, double begin, double end, long long step,
             double wall, const std::string& message = "") {
    if (path.empty()) return;
    std::string tmp = path + ".tmp";
    {
      std::ofstream f(tmp, std::ios::trunc);
      if (!f) return;  // progress reporting must never stop a run
      std::string msg;
      for (char c : message) {
        if (c == '"' || c == '\\') msg += '\\';
        msg += (c == '\n' ? ' ' : c);
      }
      f << "state = \"" << state << "\"\nstrain = " << format_real(strain)
        << "\nstrain_begin = " << format_real(begin) << "\nstrain_end = " << format_real(end)
        << "\nstep = " << step << "\nwall_s = " << format_real(wall) << "\nmessage = \"" << msg
        << "\"\n";
      if (!f) return;
    }
    std::rename(tmp.c_str(), path.c_str());
    last = std::chrono::steady_clock::now();
  }
  bool due() const {
    return !path.empty() &&
           std::chrono::steady_clock::now() - last > std::chrono::milliseconds(2000);
  }
};

const char* sig_name(int s) { return s == SIGINT ? "SIGINT" : s == SIGTERM ? "SIGTERM" : "signal"; }

}  // namespace

std::string default_output_for_scene(const std::string& scene_path) {
  return (scene_path.empty() ? std::string("monolayer-2d") : stem(scene_path)) + ".h5";
}

std::string default_checkpoint_for_output(const std::string& out) {
  std::string b = out;
  if (b.size() > 3 && b.compare(b.size() - 3, 3, ".h5") == 0) b.resize(b.size() - 3);
  return b + ".ckpt.h5";
}

int run(const RunOptions& opt) {
  const bool restart = !opt.restart_path.empty();
  SimParams p;
  std::string source;
  Checkpoint ck;
  if (restart) {
    if (!opt.scene_path.empty())
      throw InputError("lfdem run: give either a SCENE or --restart CKPT (the checkpoint holds its scene)");
    if (!opt.overrides.empty())
      throw InputError("lfdem run: --set cannot change the scene of a restarted run (the "
                       "checkpoint holds its scene); --strain extends it");
    ck = read_checkpoint(opt.restart_path);
    source = opt.restart_path + " (scene)";
    p = parse_scene(ck.scene_toml, source, "", /*check_files=*/false);
  } else if (!opt.scene_path.empty()) {
    source = opt.scene_path;
    p = load_scene_file(opt.scene_path, opt.overrides);
  } else {
    source = "<embedded default scene>";
    p = parse_scene(default_scene_toml(), source, "", true, opt.overrides);
  }
  if (opt.strain_override > 0) {
    p.strain_end = opt.strain_override;
    if (p.sample_from > p.strain_end) p.sample_from = p.strain_end;
  }
  if (!opt.backend.empty()) {
    if (opt.backend != "serial" && opt.backend != "default")
      throw InputError("lfdem run: --backend must be serial or default, got '" + opt.backend + "'");
    p.backend = opt.backend;
  }
  if (!opt.preconditioner.empty()) {
    if (opt.preconditioner == "auto") p.preconditioner = Preconditioner::Auto;
    else if (opt.preconditioner == "block_jacobi") p.preconditioner = Preconditioner::BlockJacobi;
    else if (opt.preconditioner == "ic0") p.preconditioner = Preconditioner::IC0;
    else
      throw InputError("lfdem run: --preconditioner must be auto, block_jacobi or ic0, got '" +
                       opt.preconditioner + "'");
  }

  // initial configuration
  InitialConfig cfg;
  if (restart) {
    cfg = ck.config;
    if (cfg.n() != p.N || cfg.dim != p.dim)
      throw InputError(opt.restart_path + ": checkpoint configuration does not match its scene");
  } else if (!p.init_file.empty()) {
    cfg = load_initial_config(p.init_file);
    params_from_config(p, cfg, p.init_file);
    cfg.strain = 0;  // a new run starts at strain 0 (the Lees-Edwards offset is geometry: kept)
  } else {
    cfg = generate_bidisperse(p.dim, p.N, p.size_ratio, p.large_share, p.phi, p.seed);
  }
  validate_params(p, source);
  const std::string scene_toml = scene_to_toml(p);

  // output files
  std::string out = opt.output_path;
  bool append = false;
  if (restart) {
    if (out.empty()) out = ck.trajectory;
    if (out.empty()) out = default_output_for_scene(opt.restart_path);
    append = file_exists(out) && !opt.force;
  } else {
    if (out.empty()) out = default_output_for_scene(opt.scene_path);
    if (file_exists(out) && !opt.force)
      throw InputError(out + ": output file exists; not overwriting it (use --force to replace "
                             "it, or --restart CKPT to continue its run)");
  }
  std::string ckpt = opt.checkpoint_path;
  if (ckpt.empty()) ckpt = restart ? opt.restart_path : default_checkpoint_for_output(out);
  if (!restart && file_exists(ckpt) && !opt.force)
    throw InputError(ckpt + ": checkpoint file exists; not overwriting it (use --force, or "
                            "--checkpoint PATH for another name)");

  // log
  const bool serial = p.backend == "serial";
  std::string space = serial ? "Serial" : Kokkos::DefaultExecutionSpace::name();
  int threads = serial ? 1 : (int)Kokkos::DefaultHostExecutionSpace().concurrency();
  auto log = [&](const std::string& s) {
    if (!opt.quiet) std::cerr << s << "\n";
  };
  {
    std::ostringstream o;
    o << program_version() << " | " << kokkos_configuration_summary() << "\n"
      << "scene: " << source << " | " << p.dim << "D, N = " << p.N << ", phi = " << p.phi
      << ", " << control_name(p.control) << " control "
      << (p.control == Control::Stress ? "sigma/sigma0 = " : "gammadot/gammadot0 = ")
      << p.control_value << (p.init_file.empty() ? "" : ", from " + p.init_file) << "\n"
      << "backend: " << p.backend << " (" << space << ", " << threads << " host thread"
      << (threads == 1 ? "" : "s") << ")";
    log(o.str());
  }

  SignalGuard guard;  // from here on SIGINT/SIGTERM end the run with a checkpoint
  Simulation sim(p, cfg);
  sim.reset_phase_times();  // the summary reports the steps of this invocation
  Cadence data{p.data_every}, frames{p.frame_every}, ckpts{p.checkpoint_every};
  double sum_eta = 0, sum_w = 0;
  long long total_steps_before = 0;
  if (restart) {
    RestartState rs = ck.state;
    sim.import_state(rs);
    auto gi = [&](const char* k) -> long long {
      auto it = ck.run_ints.find(k);
      if (it == ck.run_ints.end())
        throw InputError(opt.restart_path + ": not an lfdem checkpoint: missing /run/ints/" + k);
      return it->second;
    };
    data.k = gi("data_k");
    frames.k = gi("frame_k");
    ckpts.k = gi("checkpoint_k");
    auto gr = [&](const char* k) {
      auto it = ck.run_reals.find(k);
      return it == ck.run_reals.end() ? 0.0 : it->second;
    };
    sum_eta = gr("eta_sum");
    sum_w = gr("eta_weight");
    total_steps_before = sim.steps();
  }
  log("active terms: " + sim.active_terms());

  TrajectoryWriter traj;
  auto current_obs = [&]() {
    Observables o = sim.observables();
    o.step = sim.steps();
    o.strain = sim.strain();
    o.time = sim.time();
    return o;
  };
  HostFrame frame;
  auto write_frame = [&]() {
    sim.snapshot(frame);
    frame.step = sim.steps();
    frame.strain = sim.strain();
    frame.time = sim.time();
    frame.obs = current_obs();
    traj.write_frame(frame);
  };
  if (append) {
    traj.append(out, p.dim, p.N, sim.steps());
    log("output: appending to " + out + " after step " + std::to_string(sim.steps()) + " (" +
        std::to_string(traj.frames()) + " frames kept)");
  } else {
    sim.snapshot(frame);
    frame.step = sim.steps();
    frame.strain = sim.strain();
    frame.time = sim.time();
    traj.create(out, frame, scene_toml, program_version(), opt.force);
    traj.write_observables(current_obs());
    write_frame();
    log("output: " + out);
  }
  {
    std::ostringstream o;
    o << "cadences (strain): data " << p.data_every << ", frames " << p.frame_every
      << ", checkpoints " << (p.checkpoint_every > 0 ? format_real(p.checkpoint_every) : "end only")
      << " -> " << ckpt << "; run to strain " << p.strain_end << ", sampling from "
      << p.sample_from;
    log(o.str());
  }

  auto save_checkpoint = [&]() {
    Checkpoint c;
    sim.export_state(c.state);
    c.scene_toml = scene_toml;
    c.program_version = program_version();
    c.trajectory = out;
    c.strain = sim.strain();
    c.step = sim.steps();
    c.run_ints["data_k"] = data.k;
    c.run_ints["frame_k"] = frames.k;
    c.run_ints["checkpoint_k"] = ckpts.k;
    c.run_reals["eta_sum"] = sum_eta;
    c.run_reals["eta_weight"] = sum_w;
    HostFrame f;
    sim.snapshot(f);
    c.config = frame_to_config(f);
    c.config.strain = sim.strain();
    write_checkpoint(ckpt, c);
  };

  const double strain_begin = sim.strain();
  Progress prog(strain_begin, p.strain_end, opt.quiet, opt.tty);
  StatusFile status_file{opt.status_file};
  status_file.write("running", strain_begin, strain_begin, p.strain_end, sim.steps(), 0.0);
  const double end_tol = 1e-9 * std::max(1.0, p.strain_end);
  int status = kRunOk;
  std::string failure;
  while (sim.strain() < p.strain_end - end_tol) {
    if (g_signal) break;
    double stop = std::min({data.target(), frames.target(), ckpts.target(), p.strain_end});
    sim.set_next_stop_strain(stop);
    double s0 = sim.strain();
    try {
      sim.step();
    } catch (const DivergenceError& e) {
      failure = e.what();
      status = kRunDiverged;
      break;
    }
    const double s = sim.strain();
    const Observables& o = sim.observables();
    if (s >= p.sample_from) {
      double w = s - std::max(s0, p.sample_from);
      sum_eta += o.viscosity * w;
      sum_w += w;
    }
    bool last = s >= p.strain_end - end_tol;
    if (data.due(s)) { traj.write_observables(current_obs()); data.advance(s); }
    if (frames.due(s)) { write_frame(); frames.advance(s); }
    if (ckpts.due(s)) {
      ckpts.advance(s);
      if (!last) save_checkpoint();
    }
    prog.update(s, sim.steps(), o);
    if (status_file.due())
      status_file.write("running", s, strain_begin, p.strain_end, sim.steps(), prog.elapsed_s());
  }
  prog.finish();
  traj.flush();
  save_checkpoint();
  const double wall = prog.elapsed_s();
  const long steps_here = (long)(sim.steps() - total_steps_before);
  const long traj_frames = traj.frames();
  traj.close();
  // the ParaView description of the trajectory as it now stands (every outcome below)
  const std::string xdmf = xdmf_path_for(out);
  try {
    write_xdmf(out, xdmf);
  } catch (const std::exception& e) {
    std::cerr << "lfdem run: warning: no XDMF description written: " << e.what() << "\n";
  }
  if (status == kRunDiverged) {
    status_file.write(failure.find("shear jammed") != std::string::npos ? "jammed" : "diverged",
                      sim.strain(), strain_begin, p.strain_end, sim.steps(), wall, failure);
    std::cerr << "lfdem run: the run stopped: " << failure << "\n"
              << "  the last good state (strain " << sim.strain() << ", step " << sim.steps()
              << ") is in " << out << " up to its last frame and in the checkpoint " << ckpt
              << "\n";
    return kRunDiverged;
  }
  if (g_signal) {
    int s = g_signal;
    status_file.write("interrupted", sim.strain(), strain_begin, p.strain_end, sim.steps(), wall,
                      std::string("interrupted by ") + sig_name(s));
    std::cerr << "lfdem run: interrupted by " << sig_name(s) << " at strain " << sim.strain()
              << " (step " << sim.steps() << "); trajectory " << out
              << " flushed, checkpoint written to " << ckpt << "\n"
              << "  continue with: lfdem run --restart " << ckpt << "\n";
    return 128 + s;
  }
  status_file.write("done", sim.strain(), strain_begin, p.strain_end, sim.steps(), wall);
  if (!opt.quiet) {
    std::ostringstream o;
    double ds = sim.strain() - strain_begin;
    o << "done: strain " << strain_begin << " -> " << sim.strain() << " in "
      << format_duration(wall) << " wall, " << steps_here << " steps, "
      << (wall > 0 ? ds / wall : 0.0) << " strain/s; ";
    if (sum_w > 0)
      o << "mean eta_r over strain >= " << p.sample_from << ": " << sum_eta / sum_w;
    else
      o << "no sampled window (strain >= " << p.sample_from << " not reached)";
    o << "\n  trajectory " << out << " (" << traj_frames << " frames; ParaView: " << xdmf
      << "), checkpoint " << ckpt;
    const PhaseTimes& ph = sim.phase_times();
    const double tt = ph.total();
    if (tt > 0 && ph.steps > 0) {
      char b[512];
      std::snprintf(b, sizeof b,
                    "\n  time in step(): %.3g s = %.3g ms/step; neighbour %.0f%%, forces %.0f%%, "
                    "resistance %.0f%%, IC(0) factor %.0f%%, CG %.0f%%, stress %.0f%%, other %.0f%%; "
                    "CG %.1f it/step",
                    tt, 1e3 * tt / ph.steps, 100 * ph.neighbor / tt, 100 * ph.forces / tt,
                    100 * ph.resistance / tt, 100 * ph.precond / tt, 100 * ph.solve / tt,
                    100 * ph.stress / tt, 100 * ph.update / tt, (double)ph.cg_iterations / ph.steps);
      o << b;
      if (ph.ic0_shifted || ph.ic0_failed)
        o << "; IC(0) shifted " << ph.ic0_shifted << "x, failed (block Jacobi used) " << ph.ic0_failed << "x";
    }
    std::cerr << o.str() << "\n";
  }
  return kRunOk;
}

std::string run_help() {
  return R"(usage: lfdem run [SCENE.toml] [options]

Runs a simulation described by a scene (see `lfdem scene --keys`); without SCENE, the
embedded default scene (the seed's 2D system, = scenes/monolayer-2d.toml).

options:
  -o, --output OUT.h5     trajectory file (default: <scene name>.h5 in the current directory;
                          with --restart: the checkpoint's trajectory, appended to)
  --restart CKPT          continue the run saved in the checkpoint CKPT, bitwise identically
                          to an uninterrupted run; appends to the trajectory (dropping records
                          after the checkpoint) or writes OUT if it does not exist
  --checkpoint PATH       checkpoint file (default: OUT without .h5 + .ckpt.h5; with
                          --restart: CKPT itself)
  --set SECTION.KEY=VALUE override one scene key (repeatable; any key of `lfdem scene
                          --keys`, validated as in the file), e.g. --set system.phi=0.74
  --strain X              run to strain X instead of the scene's [run].strain
  --backend serial|default  execution space (default: the scene's [run].backend)
  --preconditioner auto|block_jacobi|ic0  CG preconditioner (default: the scene's
                          [solver].preconditioner; also allowed with --restart)
  --force                 replace existing output and checkpoint files
  -q, --quiet             no log, progress or summary (errors are still reported)
  --progress-lines        plain progress lines even on a terminal
  --status-file PATH      keep a small TOML status (state, strain, step, wall time) in PATH,
                          rewritten every few seconds and at the end (used by lfdem sweep)
  -h, --help              this text

Checkpoints are written every [output].checkpoint_every strain, at the end, and after SIGINT
or SIGTERM: the current step is finished, the checkpoint written, the trajectory flushed and
the program exits with status 128 + signal (130 for SIGINT). Exit status 2: bad input; 3: the
run diverged (the last good state is kept in the checkpoint).
Threads: OMP_NUM_THREADS (or KOKKOS_NUM_THREADS / --kokkos-num-threads).
)";
}

int run_main(int argc, char** argv) {
  RunOptions opt;
  try {
    for (int i = 1; i < argc; ++i) {
      std::string a = argv[i];
      auto need = [&](const std::string& o) -> std::string {
        if (i + 1 >= argc) throw InputError("lfdem run: " + o + " needs a value");
        return argv[++i];
      };
      if (a == "-h" || a == "--help") { std::cout << run_help(); return 0; }
      else if (a == "-o" || a == "--output") opt.output_path = need(a);
      else if (a == "--restart") opt.restart_path = need(a);
      else if (a == "--checkpoint") opt.checkpoint_path = need(a);
      else if (a == "--backend") opt.backend = need(a);
      else if (a == "--preconditioner") opt.preconditioner = need(a);
      else if (a == "--set") opt.overrides.push_back(need(a));
      else if (a.rfind("--set=", 0) == 0) opt.overrides.push_back(a.substr(6));
      else if (a == "--status-file") opt.status_file = need(a);
      else if (a == "--strain") {
        std::string v = need(a);
        char* e = nullptr;
        opt.strain_override = std::strtod(v.c_str(), &e);
        if (e == v.c_str() || *e || !(opt.strain_override > 0))
          throw InputError("lfdem run: --strain needs a positive number, got '" + v + "'");
      } else if (a == "--force") opt.force = true;
      else if (a == "-q" || a == "--quiet") opt.quiet = true;
      else if (a == "--progress-lines") opt.tty = 0;
      else if (a.rfind("--kokkos", 0) == 0) continue;  // consumed by Kokkos::initialize
      else if (!a.empty() && a[0] == '-')
        throw InputError("lfdem run: unknown option " + a + " (see lfdem run --help)");
      else if (opt.scene_path.empty()) opt.scene_path = a;
      else throw InputError("lfdem run: more than one SCENE given ('" + opt.scene_path + "', '" + a + "')");
    }
    return run(opt);
  } catch (const InputError& e) {
    std::cerr << "lfdem run: error: " << e.what() << "\n";
    return kRunInputError;
  } catch (const DivergenceError& e) {
    std::cerr << "lfdem run: the run cannot start: " << e.what() << "\n";
    return kRunDiverged;
  }
}

}  // namespace lfdem
