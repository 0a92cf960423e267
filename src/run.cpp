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
#include <cstring>
#include <fstream>
#include <iostream>
#include <functional>
#include <sstream>
#include <type_traits>
#include <vector>

#include "src/checkpoint.hpp"
#include "src/contention.hpp"
#include "src/convert.hpp"
#include "src/core/errors.hpp"
#include "src/io/file_guard.hpp"
#include "src/io/h5md.hpp"
#include "src/memory_estimate.hpp"
#include "src/progress.hpp"
#include "src/scene.hpp"
#include "src/simulation.hpp"
#include "src/io/xdmf.hpp"

namespace lfdem {
std::string program_version();
std::string kokkos_configuration_summary();

namespace {

volatile sig_atomic_t g_signal = 0;
// The first SIGINT/SIGTERM asks the run to stop after the current step (with a checkpoint);
// a second one, while the first is pending, ends the process at once (a run stuck somewhere
// must stay interruptible).
extern "C" void on_signal(int s) {
  if (g_signal) {
    ::signal(s, SIG_DFL);
    ::raise(s);
    return;
  }
  g_signal = s;
}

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

// The samples [run] adapt_threads decides on: read_load_sample() every
// ThreadAdapter::kIntervalS of wall time, or, for tests, LFDEM_TEST_OTHER_CORES
// ("V*COUNT,V*COUNT,...", the last value repeating): per step, V other CPU-bound threads on
// 2 cores (modelled_sample, src/contention.hpp) at a clock that advances by the interval each
// step, so that a test sees the switches at steps it knows.
struct LoadSamples {
  std::vector<double> seq;
  size_t k = 0;
  bool injected = false;
  LoadSample last;
  LoadSamples() {
    const char* v = std::getenv("LFDEM_TEST_OTHER_CORES");
    if (!v || !*v) return;
    std::stringstream in(v);
    std::string item;
    while (std::getline(in, item, ',')) {
      const size_t star = item.find('*');
      const double val = std::atof(item.substr(0, star).c_str());
      const int n = star == std::string::npos ? 1 : std::max(1, std::atoi(item.substr(star + 1).c_str()));
      seq.insert(seq.end(), n, val);
    }
    injected = !seq.empty();
  }
  // the time of this step's decision: the monotonic clock of the samples, or the test clock
  double now() const { return injected ? last.t + ThreadAdapter::kIntervalS : monotonic_s(); }
  LoadSample next(int threads, bool single) {
    if (!injected) return read_load_sample();
    const double other = seq[std::min(k, seq.size() - 1)];
    ++k;
    last = modelled_sample(last, ThreadAdapter::kIntervalS, threads, single, other, 2);
    return last;
  }
};

// The scene hash of a run's identity: the resolved scene without the keys a restart may change
// on the command line (end strain, sampling start, backend, preconditioner) or that only pick
// the backend or the preconditioner's details (serial_below, columns_apart, ic0_local_pivots,
// cg_guess_history, cg_team, adapt_threads).
std::string scene_identity_hash(const SimParams& p0) {
  SimParams p = p0;
  p.strain_end = 1;
  p.sample_from = 0;
  p.backend = "default";
  p.serial_below = 1000;
  p.columns_apart = true;  // where the columns are solved: the same arithmetic
  p.ic0_local_pivots = true;  // a preconditioner detail, like the preconditioner
  p.cg_guess_history = 3;  // CG's starting point: the same stopping rule, like the preconditioner
  p.cg_team = true;  // how CG's loops are spread over threads: the same solve, other rounding
  p.adapt_threads = AdaptThreads::Auto;  // whether the step follows the load onto one thread: the same
  p.preconditioner = Preconditioner::Auto;
  return hex64(fnv1a(scene_to_toml(p)));
}

// A restart appends to `out` only when it is the prefix of the checkpoint's own run: the same
// run id and scene hash, and exactly the frames the checkpoint had seen written, the last of
// them at the step it recorded (frames written after the checkpoint are dropped and re-written).
// Returns the step and strain of the last frame kept (step -1 when none).
std::pair<long long, double> check_same_run(const std::string& out, const std::string& ckpt_path,
                                            const Checkpoint& ck,
                                            const std::function<void(const std::string&)>& warn) {
  TrajectoryReader r(out);
  std::pair<long long, double> last_kept{-1, 0.0};
  for (int t = 0; t < r.n_frames(); ++t)
    if (r.frame_steps()[t] <= ck.step) last_kept = {r.frame_steps()[t], r.frame_strains()[t]};
  const std::string both = out + " is not the trajectory of the run in the checkpoint " + ckpt_path;
  const std::string hint = " (write the continued run to a new file with -o NEW.h5, or give the "
                           "original trajectory)";
  if (ck.run_id.empty()) {
    warn("warning: " + ckpt_path + " has no run identity (written by an older lfdem): only the "
         "dimension and N of " + out + " are checked before appending");
    return last_kept;
  }
  if (r.run_id().empty())
    throw InputError(both + ": " + out + " carries no run identity (another program or an older "
                     "lfdem wrote it)" + hint);
  if (r.run_id() != ck.run_id)
    throw InputError(both + ": " + out + " belongs to run " + r.run_id() + ", the checkpoint to run " +
                     ck.run_id + hint);
  if (r.scene_hash() != ck.scene_hash) {
    // The same run id with another hash: an lfdem before this check kept the run id across a
    // restart but hashed the scene in its own words, so a newer binary's new keys (at their
    // defaults) changed the hash. Both scenes are read again here and compared as this lfdem
    // resolves them; only a real difference refuses.
    auto resolved = [](const std::string& text, const std::string& origin) -> std::string {
      try {
        return scene_identity_hash(parse_scene(text, origin, "", false));
      } catch (const std::exception&) {
        return "";  // unreadable here: no evidence that the scenes agree
      }
    };
    const std::string ht = resolved(r.scene_toml(), out + " (its scene)");
    if (ht.empty() || ht != resolved(ck.scene_toml, ckpt_path + " (its scene)"))
      throw InputError(both + ": their scenes differ (scene hash " + r.scene_hash() + " vs " +
                       ck.scene_hash + ")" + hint);
    warn("note: " + out + " and " + ckpt_path + " carry different scene hashes (" + r.scene_hash() +
         ", " + ck.scene_hash + ": written by different lfdem versions) but resolve to the same "
         "scene; appending");
  }
  auto fi = ck.run_ints.find("traj_frames");
  auto ls = ck.run_ints.find("last_frame_step");
  if (fi == ck.run_ints.end() || ls == ck.run_ints.end()) return last_kept;
  const auto& steps = r.frame_steps();
  long long kept = 0, last = -1;
  for (long long s : steps)
    if (s <= ck.step) { ++kept; last = s; }
  if (kept != fi->second || (kept > 0 && last != ls->second))
    throw InputError(both + ": " + out + " holds " + std::to_string(kept) + " frames up to the "
                     "checkpoint's step " + std::to_string(ck.step) +
                     (kept > 0 ? " (the last at step " + std::to_string(last) + ")" : std::string()) +
                     ", the checkpoint expects " + std::to_string(fi->second) +
                     (fi->second > 0 ? " (the last at step " + std::to_string(ls->second) + ")" : std::string()) +
                     hint);
  return last_kept;
}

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
      throw InputError("give either a SCENE or --restart CKPT (the checkpoint holds its scene)");
    if (!opt.overrides.empty())
      throw InputError("--set cannot change the scene of a restarted run (the checkpoint holds "
                       "its scene); --strain extends it");
    ck = read_checkpoint(opt.restart_path);
    validate_checkpoint(ck, opt.restart_path);
    source = opt.restart_path + " (scene)";
    p = parse_scene(ck.scene_toml, source, "", /*check_files=*/false);
  } else if (!opt.scene_path.empty()) {
    source = opt.scene_path;
    p = load_scene_file(opt.scene_path, opt.overrides);
  } else {
    source = "<embedded default scene>";
    p = parse_scene(default_scene_toml(), source, "", true, opt.overrides);
  }
  // --strain 0: evaluate the starting state only (its observable row, frame and checkpoint);
  // the scene (and so the checkpoint's scene) keeps its [run].strain, which --restart goes on to
  if (opt.strain_override > 0) p.strain_end = opt.strain_override;
  const bool evaluate_only = opt.strain_override == 0;
  if (evaluate_only && restart)
    throw InputError("--strain 0 evaluates a new run's starting configuration; with "
                     "--restart give a strain beyond the checkpoint's");
  if (!opt.backend.empty()) {
    if (opt.backend != "serial" && opt.backend != "default")
      throw InputError("--backend must be serial or default, got '" + opt.backend + "'");
    p.backend = opt.backend;
  }
  if (!opt.preconditioner.empty()) {
    if (opt.preconditioner == "auto") p.preconditioner = Preconditioner::Auto;
    else if (opt.preconditioner == "block_jacobi") p.preconditioner = Preconditioner::BlockJacobi;
    else if (opt.preconditioner == "ic0") p.preconditioner = Preconditioner::IC0;
    else
      throw InputError("--preconditioner must be auto, block_jacobi or ic0, got '" +
                       opt.preconditioner + "'");
  }

  if (restart || p.init_file.empty()) check_memory(p, source);  // before anything is allocated

  // initial configuration
  InitialConfig cfg;
  if (restart) {
    cfg = ck.config;
    if (cfg.n() != p.N || cfg.dim != p.dim)
      throw InputError(opt.restart_path + ": checkpoint configuration does not match its scene");
  } else if (!p.init_file.empty()) {
    cfg = load_initial_config(p.init_file);
    params_from_config(p, cfg, p.init_file);
    check_memory(p, source);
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
  }
  std::string ckpt = opt.checkpoint_path;
  if (ckpt.empty()) ckpt = restart ? opt.restart_path : default_checkpoint_for_output(out);
  // one file per role, all of them in writable directories, checked before anything is written
  require_writable_dir(out, "-o");
  require_writable_dir(ckpt, "--checkpoint");
  if (same_file(out, ckpt))
    throw InputError("-o " + out + " and --checkpoint " + ckpt + " name the same file; the "
                     "checkpoint would replace the trajectory");
  if (restart && same_file(out, opt.restart_path))
    throw InputError("-o " + out + " is the checkpoint given to --restart");
  for (const auto& in : {opt.scene_path, p.init_file}) {
    if (same_file(in, out)) throw InputError("-o " + out + " is the run's input " + in);
    if (same_file(in, ckpt)) throw InputError("--checkpoint " + ckpt + " is the run's input " + in);
  }
  // held until run() returns: a second run cannot touch these files meanwhile
  FileLock out_lock, ckpt_lock;
  out_lock.acquire(out, "-o");
  ckpt_lock.acquire(ckpt, "--checkpoint");
  if (!restart && file_exists(out) && !opt.force)
    throw InputError(out + ": output file exists; not overwriting it (use --force to replace "
                           "it, or --restart CKPT to continue its run)");
  if (!restart && file_exists(ckpt) && !opt.force)
    throw InputError(ckpt + ": checkpoint file exists; not overwriting it (use --force, or "
                            "--checkpoint PATH for another name)");

  // log. Small systems on a multi-threaded host build run on one thread ([run].serial_below):
  // there two threads lose to one (perf/README.md "Session 16": N = 150)
  SimParams ps = p;
  // and so does any run given one thread: Serial is the same arithmetic without OpenMP's
  // dispatch, 12 % faster at N = 500 (perf/README.md "Small systems on one thread");
  // serial_below = 0 keeps OpenMP on any thread count
  const bool host_space = std::is_same<Kokkos::DefaultExecutionSpace, Kokkos::DefaultHostExecutionSpace>::value;
  const int given = (int)Kokkos::DefaultExecutionSpace().concurrency();
  const bool below = p.N < p.serial_below;
  const bool small_serial = p.backend == "default" && host_space && p.serial_below > 0 && (below || given == 1);
  if (small_serial) ps.backend = "serial";
  // ... whose threads may still solve the two stress-control columns side by side
  if (small_serial) ps.host_task_threads = given;
  // [run] adapt_threads (src/contention.hpp): a step on all threads goes onto one while other
  // processes hold the cores. src/omp_env.cpp says whether the count was chosen and whether
  // the machine was busy at start (then the run starts on one thread whatever the key says:
  // what it did before, with OMP_NUM_THREADS = 1)
  auto env_is_1 = [](const char* k) {
    const char* v = std::getenv(k);
    return v && !std::strcmp(v, "1");
  };
  const bool threads_auto = env_is_1("LFDEM_OMP_THREADS_AUTO"), busy_start = env_is_1("LFDEM_OMP_START_SINGLE");
  ::unsetenv("LFDEM_OMP_THREADS_AUTO");
  ::unsetenv("LFDEM_OMP_START_SINGLE");
  const bool multi = p.backend == "default" && host_space && !small_serial && given > 1;
  bool adapt_failed = false;
  const bool adapt_on = multi && (p.adapt_threads == AdaptThreads::Always ||
                               (p.adapt_threads == AdaptThreads::Auto && threads_auto));
  const bool start_single = multi && busy_start;
  // a thread count of the user's own ("auto" keeps it): the same measurement, to say once that
  // other processes hold the cores and how to let the run follow them
  bool advise = multi && !adapt_on && p.adapt_threads == AdaptThreads::Auto;
  if (start_single) ps.backend = "serial";
  if (busy_start) ps.host_task_threads = 1;  // no second thread beside a one-thread step either
  const bool serial = ps.backend == "serial";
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
      << (threads == 1 ? "" : "s")
      << (small_serial ? (below ? "; N < [run].serial_below = " + std::to_string(p.serial_below) + ": instead of"
                                : std::string("; one thread given: instead of")) +
                             " OpenMP on " + std::to_string(given) + (given == 1 ? " thread" : " threads") +
                             (ps.columns_apart && ps.host_task_threads >= 2 && p.control == Control::Stress
                                  ? "; the two CG columns side by side on 2 of them"
                                  : "")
                       : std::string())
      << (start_single ? std::string("; one thread given the load at start: instead of OpenMP on ") +
                             std::to_string(given) + " threads" +
                             (adapt_on ? ", on which it goes on once the cores are free ([run] adapt_threads)" : "")
                       : std::string())
      << ")";
    if (adapt_on && !start_single)
      o << "\nthreads: onto one while other processes hold the cores ([run] adapt_threads)";
    if (const char* fc = std::getenv("LFDEM_OMP_FREE_CORES")) {  // src/omp_env.hpp
      if (!serial) o << "\nthreads: " << fc << " (OMP_NUM_THREADS chooses the count)";
      if (start_single) o << "\nthreads: " << fc;
      ::unsetenv("LFDEM_OMP_FREE_CORES");
    }
    log(o.str());
  }

  SignalGuard guard;  // from here on SIGINT/SIGTERM end the run with a checkpoint
  // a restart is built from the checkpoint's state directly (no evaluation of its own)
  Simulation sim = restart ? Simulation(ps, ck.state) : Simulation(ps, cfg);
  sim.reset_phase_times();  // the summary reports the steps of this invocation
  Cadence data{p.data_every}, frames{p.frame_every}, ckpts{p.checkpoint_every};
  double sum_eta = 0, sum_w = 0;
  long long total_steps_before = 0;
  if (restart) {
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

  // run identity: a new run draws its id, a restart keeps the checkpoint's
  const std::string run_id =
      restart && !ck.run_id.empty() ? ck.run_id : hex64(random_u64());
  // (and its scene hash: the trajectory being continued carries the hash its first binary
  // computed, which a newer binary's key table may word differently)
  const std::string scene_hash =
      restart && !ck.scene_hash.empty() ? ck.scene_hash : scene_identity_hash(p);
  if (restart && !ck.has_checksum)
    log("warning: " + opt.restart_path + " has no checksum (written by an older lfdem); its "
        "contents are validated but bit errors cannot be detected");

  TrajectoryWriter traj;
  auto current_obs = [&]() {
    Observables o = sim.output_observables();  // the stress groups as [output] stress_parts books them
    o.step = sim.steps();
    o.strain = sim.strain();
    o.time = sim.time();
    return o;
  };
  HostFrame frame;
  long long last_frame_step = -1;
  double last_frame_strain = 0;
  // Free space first: a frame that does not fit stops the run cleanly before HDF5 runs into
  // the full disk half-way through it.
  // (LFDEM_NO_SPACE_CHECK=1 turns it off: the fault tests exercise HDF5's own ENOSPC path)
  static const bool space_check = !std::getenv("LFDEM_NO_SPACE_CHECK");
  auto check_space = [&](size_t contacts) {
    if (!space_check) return;
    const long long need = 2 * (long long)(72 * (size_t)p.N + 80 * contacts + 1024) + (256 << 10);
    const long long fb = free_bytes(out);
    if (fb >= 0 && fb < need)
      throw std::runtime_error(out + ": no space left on device (" + std::to_string(fb) +
                               " bytes free; the next frame needs about " + std::to_string(need / 2) +
                               " bytes and some slack)");
  };
  auto write_frame = [&]() {
    sim.snapshot(frame);
    frame.step = sim.steps();
    frame.strain = sim.strain();
    frame.time = sim.time();
    frame.obs = current_obs();
    check_space(frame.c_p0.size());
    traj.write_frame(frame);
    last_frame_step = frame.step;
    last_frame_strain = frame.strain;
  };
  if (append) {
    const auto kept = check_same_run(out, opt.restart_path, ck, log);
    last_frame_step = kept.first;
    last_frame_strain = kept.second;
    traj.append(out, p.dim, p.N, sim.steps());
    log("output: appending to " + out + " after step " + std::to_string(sim.steps()) + " (" +
        std::to_string(traj.frames()) + " frames kept)" +
        (opt.output_path.empty()
             ? "; this is the trajectory named in the checkpoint (-o NEW.h5 continues into a new file)"
             : ""));
  } else {
    // The new trajectory is written under a temporary name and moved over OUT only once it
    // holds its first frame: a run that fails before that leaves an existing OUT untouched.
    sim.snapshot(frame);
    frame.step = sim.steps();
    frame.strain = sim.strain();
    frame.time = sim.time();
    const std::string tmp = out + ".tmp." + std::to_string((long)::getpid());
    try {
      check_space(frame.c_p0.size());
      traj.create(tmp, frame, scene_toml, program_version(), true);
      traj.write_identity(run_id, scene_hash);
      traj.write_observables(current_obs());
      write_frame();
      traj.move_to(out);
    } catch (const std::runtime_error& e) {
      traj.close();
      std::remove(tmp.c_str());
      if (dynamic_cast<const InputError*>(&e)) throw;
      throw InputError(e.what());
    }
    log("output: " + out);
  }
  {
    std::ostringstream o;
    o << "cadences (strain): data " << p.data_every << ", frames " << p.frame_every
      << ", checkpoints " << (p.checkpoint_every > 0 ? format_real(p.checkpoint_every) : "end only")
      << " -> " << ckpt << "; ";
    if (evaluate_only) o << "--strain 0: evaluating the starting configuration only";
    else o << "run to strain " << p.strain_end << ", sampling from " << p.sample_from;
    log(o.str());
  }

  auto save_checkpoint = [&]() {
    traj.flush();  // every queued row up to this step on disk before the checkpoint names it
    Checkpoint c;
    sim.export_state(c.state);
    c.scene_toml = scene_toml;
    c.program_version = program_version();
    c.trajectory = out;
    c.strain = sim.strain();
    c.step = sim.steps();
    c.run_id = run_id;
    c.scene_hash = scene_hash;
    c.run_ints["data_k"] = data.k;
    c.run_ints["frame_k"] = frames.k;
    c.run_ints["checkpoint_k"] = ckpts.k;
    c.run_ints["traj_frames"] = traj.frames();
    c.run_ints["last_frame_step"] = std::max(last_frame_step, 0LL);
    c.run_reals["eta_sum"] = sum_eta;
    c.run_reals["eta_weight"] = sum_w;
    c.run_reals["last_frame_strain"] = last_frame_strain;
    write_checkpoint(ckpt, c);
  };

  const double strain_begin = sim.strain();
  const double strain_end = evaluate_only ? strain_begin : p.strain_end;
  Progress prog(strain_begin, strain_end, opt.quiet, opt.tty);
  StatusFile status_file{opt.status_file};
  status_file.write("running", strain_begin, strain_begin, strain_end, sim.steps(), 0.0);
  const double end_tol = 1e-9 * std::max(1.0, strain_end);
  int status = kRunOk;
  std::string failure;
  // A run that cannot finish: the strain moves, but by so little per step that the end is
  // more than 1e12 steps away, 1000 steps in a row (gamma_dot <= 0 is left to jam_steps).
  long long crawling = 0;
  LoadSamples load;
  ThreadAdapter adapter(given, start_single, load.now());
  long single_steps = 0;  // steps on one thread by adapt_threads (the summary)
  while (sim.strain() < strain_end - end_tol) {
    if (g_signal) break;
    double stop = std::min({data.target(), frames.target(), ckpts.target(), strain_end});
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
    if (s > s0 && p.strain_end - s > 1e12 * (s - s0)) {
      if (++crawling >= 1000) {
        std::ostringstream m;
        m << "the strain advances by only " << (s - s0) << " per step (dt " << o.dt << ", gamma_dot "
          << o.shear_rate << "): about " << (p.strain_end - s) / (s - s0) << " steps to strain "
          << p.strain_end << " (" << (p.control == Control::Stress ? "sigma/sigma0" : "gammadot/gammadot0")
          << " = " << p.control_value << " too small?)";
        failure = m.str();
        status = kRunDiverged;
        break;
      }
    } else {
      crawling = 0;
    }
    if (s >= p.sample_from) {
      double w = s - std::max(s0, p.sample_from);
      sum_eta += o.viscosity * w;
      sum_w += w;
    }
    bool last = s >= strain_end - end_tol;
    try {
      if (data.due(s)) { traj.write_observables(current_obs()); data.advance(s); }
      if (frames.due(s)) { write_frame(); frames.advance(s); }
      if (ckpts.due(s)) {
        ckpts.advance(s);
        if (!last) save_checkpoint();
      }
    } catch (const std::runtime_error& e) {  // full disk, I/O error (InputError: checkpoint)
      failure = e.what();
      status = kRunOutputError;
      break;
    }
    if (adapt_on && adapter.single()) ++single_steps;
    if (((adapt_on && !adapt_failed) || advise) && !last && adapter.due(load.now())) {
      const bool was = adapter.single();
      const bool now = adapter.sample(load.next(given, was));
      if (now != was) {
        std::ostringstream m;
        char b[64];
        std::snprintf(b, sizeof b, "%.2g of a core each", adapter.window().running / given);
        m << "strain " << s << " (step " << sim.steps() << "): ";
        if (now) m << "other processes hold the cores (the " << given << " threads got " << b << ")";
        if (advise) {  // a count of the user's own: said once, nothing switched
          advise = false;
          m << "; with the thread count given, the run keeps its threads ([run] adapt_threads = "
            << "\"always\" would step on one thread meanwhile, as without a count)";
        } else {
          if (now)
            m << ": stepping on one thread (Serial) ([run] adapt_threads)";
          else
            m << "the cores are free again: stepping on " << given << " threads ("
              << Kokkos::DefaultExecutionSpace::name() << ")";
          try {
            sim.rebuild_on(now ? "serial" : "default", ps.host_task_threads);
          } catch (const std::exception& e) {  // the simulation is kept: go on as it is
            m << " failed (" << e.what() << "); no more switches";
            adapt_failed = true;
          }
        }
        if (!opt.quiet) prog.message(m.str());
      }
    }
    prog.update(s, sim.steps(), sim.observables());  // (not o: a switch above rebuilt sim)
    if (status_file.due())
      status_file.write("running", s, strain_begin, strain_end, sim.steps(), prog.elapsed_s());
  }
  prog.finish();
  std::string ckpt_failure;
  try {
    traj.flush();
  } catch (const std::runtime_error& e) {
    if (status == kRunOk) { failure = e.what(); status = kRunOutputError; }
  }
  try {
    save_checkpoint();
  } catch (const std::runtime_error& e) {
    ckpt_failure = e.what();
    if (status == kRunOk) status = kRunOutputError;
  }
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
  const bool have_ckpt = file_exists(ckpt);
  std::string ckpt_state = "in the checkpoint " + ckpt;
  if (!ckpt_failure.empty()) {
    ckpt_state = "NOT in a checkpoint";
    if (ckpt_failure != failure) ckpt_state += " (" + ckpt_failure + ")";
    ckpt_state += have_ckpt ? "; " + ckpt + " keeps the previous checkpoint" : "; no checkpoint exists";
  }
  if (status == kRunOutputError) {
    if (failure.empty()) failure = ckpt_failure;
    status_file.write("output_error", sim.strain(), strain_begin, strain_end, sim.steps(), wall, failure);
    std::cerr << "lfdem run: output failed: " << failure << "\n"
              << "  " << out << " keeps its " << traj_frames << " completely written frames; the state at "
              << "strain " << sim.strain() << " (step " << sim.steps() << ") is " << ckpt_state << "\n"
              << (have_ckpt ? "  free space, then continue with: lfdem run --restart " + ckpt
                            : "  free space, then start the run again")
              << "\n";
    return kRunOutputError;
  }
  if (status == kRunDiverged) {
    status_file.write(failure.find("shear jammed") != std::string::npos ? "jammed" : "diverged",
                      sim.strain(), strain_begin, strain_end, sim.steps(), wall, failure);
    std::cerr << "lfdem run: the run stopped: " << failure << "\n"
              << "  the last good state (strain " << sim.strain() << ", step " << sim.steps()
              << ") is in " << out << " up to its last frame and " << ckpt_state << "\n";
    return kRunDiverged;
  }
  if (g_signal) {
    int s = g_signal;
    status_file.write("interrupted", sim.strain(), strain_begin, strain_end, sim.steps(), wall,
                      std::string("interrupted by ") + sig_name(s));
    std::cerr << "lfdem run: interrupted by " << sig_name(s) << " at strain " << sim.strain()
              << " (step " << sim.steps() << "); trajectory " << out
              << " flushed, checkpoint written to " << ckpt << "\n"
              << "  continue with: lfdem run --restart " << ckpt << "\n";
    return 128 + s;
  }
  status_file.write("done", sim.strain(), strain_begin, strain_end, sim.steps(), wall);
  if (!opt.quiet) {
    std::ostringstream o;
    double ds = sim.strain() - strain_begin;
    o << "done: strain " << strain_begin << " -> " << sim.strain() << " in "
      << format_duration(wall) << " wall, " << steps_here << " steps, "
      << (wall > 0 ? ds / wall : 0.0) << " strain/s; ";
    if (evaluate_only)
      o << "eta_r of the starting configuration: " << sim.observables().viscosity;
    else if (sum_w > 0)
      o << "mean eta_r over strain >= " << p.sample_from << " ([run].sample_from): " << sum_eta / sum_w;
    else
      o << "no sampled window: the run ended at strain " << sim.strain()
        << ", before [run].sample_from = " << p.sample_from
        << " (the steady-state window; run longer, or set [run].sample_from to average earlier)";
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
      if (ph.cg_iterations_rp > 0) {
        std::snprintf(b, sizeof b, " (rate-independent column %.1f, rate-proportional %.1f)",
                      (double)(ph.cg_iterations - ph.cg_iterations_rp) / ph.steps,
                      (double)ph.cg_iterations_rp / ph.steps);
        o << b;
      }
      if (ph.cg_step_solves > 0) {
        if (ph.cg_tol_max > ph.cg_tol_min)
          std::snprintf(b, sizeof b, " at tolerance %.2g to %.2g, geometric mean %.2g ([solver] cg_rate_error)",
                        ph.cg_tol_min, ph.cg_tol_max, std::pow(10.0, ph.cg_log_tol_sum / ph.cg_step_solves));
        else
          std::snprintf(b, sizeof b, " at tolerance %.2g", ph.cg_tol_max);
        o << b;
      }
      if (ph.cg_apart_solves > 0)
        o << "; the two columns solved side by side on 2 threads ([solver] columns_apart)";
      if (ph.cg_seq_solves > 0)
        o << "; the two columns solved one after the other ([solver] columns_apart)";
      if (ph.cg_team_solves > 0)
        o << "; each solve phase, IC(0) factorisation, operator build, force gather, velocity update "
             "and pair update in one parallel region of "
          << ph.cg_team_threads << " threads ([solver] cg_team)";
      if (ph.cg_guesses > 0)
        o << "; column 0's initial guess from its last " << p.cg_guess_history
          << " solutions ([solver] cg_guess_history)";
      if (ph.stress_parts_rows > 0) {
        std::snprintf(b, sizeof b,
                      "\n  per-force stress groups of %ld written rows: %.3g s (%.2g%% of the time in step()), "
                      "%.1f CG it/row",
                      ph.stress_parts_rows, ph.stress_parts, 100 * ph.stress_parts / tt,
                      (double)ph.stress_parts_cg_iterations / ph.stress_parts_rows);
        o << b;
      }
      if (ph.ic0_factors > 0 && ph.ic0_domains_sum > ph.ic0_factors) {
        std::snprintf(b, sizeof b, "; IC(0) %.3g domains, separator %.3g%% of the particles",
                      (double)ph.ic0_domains_sum / ph.ic0_factors,
                      100.0 * ph.ic0_separator_sum / (ph.ic0_particles_sum > 0 ? ph.ic0_particles_sum : 1));
        o << b;
      }
      if (ph.ic0_shifted || ph.ic0_failed)
        o << "; IC(0) shifted " << ph.ic0_shifted << "x, failed (block Jacobi used) " << ph.ic0_failed << "x";
      if (ph.ic0_local_pivots > 0 && ph.ic0_factors > 0) {
        std::snprintf(b, sizeof b, "; IC(0) pivots replaced by A_ii %.3g per factorisation",
                      (double)ph.ic0_local_pivots / ph.ic0_factors);
        o << b;
      }
      if (p.dt_rule == DtRule::LocalError && ph.steps > 0)
        o << "\n  dt_rule local_error: local error per step mean " << format_real(ph.local_error_sum / ph.steps) << " max "
          << format_real(ph.local_error_max) << " a_s; " << ph.rejected_steps << " steps taken again with a smaller dt";
    }
    if (adapt_on && (adapter.switches() > 0 || single_steps > 0))
      o << "\n  threads ([run] adapt_threads): " << single_steps << " of " << steps_here
        << " steps on one thread (other processes held the cores), " << adapter.switches() << " switch"
        << (adapter.switches() == 1 ? "" : "es");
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
  --strain X              run to strain X instead of the scene's [run].strain; X = 0:
                          evaluate the starting configuration only (its observable row and
                          frame at strain 0 and a checkpoint, from which --restart runs on to
                          the scene's [run].strain), then exit 0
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
the program exits with status 128 + signal (130 for SIGINT); a second signal ends it at once.
Exit status 2: bad input; 3: the run diverged (the last good state is kept in the checkpoint);
4: an output could not be written (full disk: every complete frame stays readable).
While a run writes OUT and its checkpoint it holds the locks OUT.lock and CKPT.lock; a second
run on the same files is refused, naming the process that holds them.
Threads: OMP_NUM_THREADS (or KOKKOS_NUM_THREADS / --kokkos-num-threads).
)";
}

int run_main(int argc, char** argv) {
  RunOptions opt;
  try {
    for (int i = 1; i < argc; ++i) {
      std::string a = argv[i];
      auto need = [&](const std::string& o) -> std::string {
        if (i + 1 >= argc) throw InputError("" + o + " needs a value");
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
        if (e == v.c_str() || *e || !(opt.strain_override >= 0) || !std::isfinite(opt.strain_override))
          throw InputError("--strain needs a number >= 0, got '" + v + "'");
      } else if (a == "--force") opt.force = true;
      else if (a == "-q" || a == "--quiet") opt.quiet = true;
      else if (a == "--progress-lines") opt.tty = 0;
      else if (a.rfind("--kokkos", 0) == 0) continue;  // consumed by Kokkos::initialize
      else if (!a.empty() && a[0] == '-')
        throw InputError("unknown option " + a + " (see lfdem run --help)");
      else if (opt.scene_path.empty()) opt.scene_path = a;
      else throw InputError("more than one SCENE given ('" + opt.scene_path + "', '" + a + "')");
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
