// The `lfdem` command: dispatches to run, scene, convert, analyze, rigidity, version.
// Kokkos is initialised only for `run` (the only command that launches kernels) and never for
// --help. scene, convert, analyze and rigidity are host-only code (no Kokkos calls on their
// paths), so they never start Kokkos and nothing but their own output reaches stdout.
#include <Kokkos_Core.hpp>
#include <hdf5.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "src/convert.hpp"
#include "src/core/errors.hpp"
#include "src/memory_estimate.hpp"
#include "src/omp_env.hpp"
#include "src/run.hpp"
#include "src/io/observables.hpp"
#include "src/scene.hpp"
#include "src/app/sweep.hpp"

#include "analysis/cli.hpp"

namespace lfdem {
std::string program_version();
}

namespace {

const char* kHelp = R"(usage: lfdem COMMAND [options]      (lfdem COMMAND --help for each command)

Lubricated-flow DEM of dense suspensions under shear (a Kokkos re-implementation of LF_DEM).

commands:
  run [SCENE.toml]    run a simulation (HDF5 trajectory, checkpoints, restart); without a
                      scene, the embedded default (the seed's 2D system)
  scene [SCENE.toml]  check a scene and print it resolved (--print), the key reference
                      (--keys) or the embedded default scene (--default)
  convert IN OUT      between our HDF5 trajectories and LF_DEM's text formats (configuration
                      .dat, par_, int_), and LF_DEM parameter files to scenes
  sweep SWEEP.toml    a grid of state points (phi, sigma/sigma0, seeds, any scene key): run
                      locally (resumable) or as a Slurm job array; `sweep collect DIR`
                      tabulates them (sweep.csv, sweep.h5) with the state-diagram lines
  analyze TRAJ.h5     contact-network analyses of a trajectory
  rigidity NET.txt    (3,3) pebble-game rigid clusters and k-neighbour clusters of one 2D
                      contact network (format: docs/rigidity-format.md; --json)
  version             print the program version

Threads: OMP_NUM_THREADS or KOKKOS_NUM_THREADS (or --kokkos-num-threads=N).
)";

const char* kSceneHelp = R"(usage: lfdem scene [SCENE.toml] [--set SECTION.KEY=VALUE ...] [--print | -o OUT.toml]
       lfdem scene --keys | --observables | --default

Validates SCENE (default: the embedded default scene) with its --set overrides and reports the
first problem with its file:line (or the --set that caused it). Options:
  --set S.K=V override one key (repeatable), validated exactly like the file
  --print     print the resolved scene (every key with its value), as TOML
  -o OUT      write the resolved scene to OUT (a scene that `lfdem run OUT` runs as is)
  --keys      list every section and key with its type, default and meaning
  --observables  list every observable a run writes (/observables/<name>): unit, meaning,
              the LF_DEM data_ column it fills
  --default   print the embedded default scene (identical to scenes/monolayer-2d.toml)
  -h, --help  this text
)";

bool wants_help(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (!std::strcmp(argv[i], "-h") || !std::strcmp(argv[i], "--help")) return true;
  return false;
}

int scene_main(int argc, char** argv) {
  std::string path, out;
  std::vector<std::string> overrides;
  bool print = false, keys = false, def = false, obs = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto need = [&]() -> std::string {
      if (i + 1 >= argc) throw lfdem::InputError("lfdem scene: " + a + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") { std::cout << kSceneHelp; return 0; }
    else if (a == "--print") print = true;
    else if (a == "--set") overrides.push_back(need());
    else if (a.rfind("--set=", 0) == 0) overrides.push_back(a.substr(6));
    else if (a == "-o" || a == "--output") out = need();
    else if (a == "--keys") keys = true;
    else if (a == "--observables") obs = true;
    else if (a == "--default") def = true;
    else if (!a.empty() && a[0] == '-') throw lfdem::InputError("unknown option " + a);
    else if (path.empty()) path = a;
    else throw lfdem::InputError("more than one scene given");
  }
  if (keys) { std::cout << lfdem::scene_key_reference(); return 0; }
  if (obs) { std::cout << lfdem::observables_listing(); return 0; }
  if (def) { std::cout << lfdem::default_scene_toml(); return 0; }
  lfdem::SimParams p = path.empty()
                           ? lfdem::parse_scene(lfdem::default_scene_toml(), "<embedded default scene>",
                                                "", true, overrides)
                           : lfdem::load_scene_file(path, overrides);
  if (!out.empty()) {
    std::string tmp = out + ".tmp";
    {
      std::ofstream f(tmp, std::ios::trunc);
      f << lfdem::scene_to_toml(p);
      if (!f) throw lfdem::InputError(out + ": cannot write the scene");
    }
    if (std::rename(tmp.c_str(), out.c_str()) != 0)
      throw lfdem::InputError(out + ": cannot write the scene");
  }
  if (print) std::cout << lfdem::scene_to_toml(p);
  else if (!out.empty()) std::cerr << "wrote " << out << "\n";
  else {
    const long long avail = lfdem::available_memory_bytes();
    std::cout << (path.empty() ? "<embedded default scene>" : path) << ": ok; a run needs about "
              << lfdem::format_bytes(lfdem::estimated_run_bytes(p)) << " of memory";
    if (avail > 0) {
      std::cout << " (" << lfdem::format_bytes((double)avail) << " available";
      if (lfdem::estimated_run_bytes(p) > (double)avail) std::cout << ": lfdem run will refuse it";
      std::cout << ")";
    }
    std::cout << "\n";
  }
  return 0;
}

// Kokkos lifetime for one command.
template <class F>
int with_kokkos(int argc, char** argv, F f) {
  if (wants_help(argc, argv)) return f(argc, argv);
  Kokkos::initialize(argc, argv);
  int rc;
  try {
    rc = f(argc, argv);
  } catch (...) {
    Kokkos::finalize();
    throw;
  }
  Kokkos::finalize();
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  // No HDF5 clean-up at exit: every file is closed explicitly, and after a failed write (a
  // full disk) HDF5's exit handler would retry closing that file and crash.
  H5dont_atexit();
  if (argc < 2) { std::cerr << kHelp; return 2; }
  std::string cmd = argv[1];
  // OpenMP defaults before the OpenMP runtime is used (may re-execute the program once)
  if ((cmd == "run" || cmd == "analyze" || cmd == "rigidity") && !wants_help(argc - 1, argv + 1))
    lfdem::apply_omp_env_defaults(argc, argv);
  // the command sees argv[0] = its name
  int sargc = argc - 1;
  char** sargv = argv + 1;
  try {
    if (cmd == "-h" || cmd == "--help" || cmd == "help") { std::cout << kHelp; return 0; }
    if (cmd == "version" || cmd == "--version") { std::cout << lfdem::program_version() << "\n"; return 0; }
    if (cmd == "run") return with_kokkos(sargc, sargv, lfdem::run_main);
    if (cmd == "scene") return scene_main(sargc, sargv);
    if (cmd == "sweep") return lfdem::sweep_main(sargc, sargv);
    if (cmd == "convert") return lfdem::convert_main(sargc, sargv);
    if (cmd == "analyze" || cmd == "rigidity") {
      auto fn = cmd == "analyze" ? &lfdem::analysis::analyze_main : &lfdem::analysis::rigidity_main;
      if (!fn) {
        std::cerr << "lfdem " << cmd << ": not available in this build (the analysis library "
                  << "does not provide it yet)\n";
        return 2;
      }
      return fn(sargc, sargv);  // host-only analyses: no Kokkos
    }
    std::cerr << "lfdem: unknown command '" << cmd << "'\n\n" << kHelp;
    return 2;
  } catch (const lfdem::InputError& e) {
    std::cerr << "lfdem " << cmd << ": error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "lfdem " << cmd << ": error: " << e.what() << "\n";
    return 1;
  }
}
