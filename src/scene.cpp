// Scene parsing and validation (toml++), the resolved-scene writer and the embedded default.
#include "src/scene.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <climits>
#include <cstdlib>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <limits>
#include <set>
#include <sstream>
#include <sys/stat.h>

#include "src/core/errors.hpp"
#include "src/initial_config.hpp"
#include "src/terms.hpp"

namespace lfdem {

// Keep this text identical to scenes/monolayer-2d.toml (a test compares them).
static const char* kDefaultScene = R"TOML(# The seed's system (Orsi et al.): a 2D monolayer of 2000 bidisperse discs (1:1.4, equal
# area shares) at phi = 0.76 under stress control sigma/sigma0 = 100, strongly frictional
# (mu = 100), short-range repulsion lambda = 0.05, lubrication with delta = 1e-3.
# This is also the embedded default of `lfdem run` without a scene.

[system]
dimension = 2
N = 2000
size_ratio = 1.4
large_share = 0.5
phi = 0.76
seed = 1

[control]
mode = "stress"
value = 100.0
jam_steps = 1000

[hydrodynamics]
lubrication = "tangential"
delta = 1e-3
max_gap = 0.5
sd_coeff = 1.0

[contacts]
friction = "coulomb"
mu = 100.0
kn = 1e4
kt = 5e3
relaxation_time = 1e-3
relaxation_time_tan = 0.0

[repulsion]
amplitude = 1.0
length = 0.05

[conventions]
# LF_DEM's conventions (repulsion prefactor a_i a_j/(a_i+a_j), Y^M stresslet, approximate
# dashpot torque, no Einstein term): the paper's data follow them (results/README.md).
# false: the seed's formulas as the paper writes them.
lfdem_compat = true

[integration]
method = "euler"
disp_max = 1e-3

[solver]
cg_tol = 1e-4
cg_tol_start = 1e-10
cg_rate_error = 5e-3     # stress control: looser solves where contacts carry little stress
cg_tol_max = 1e-3
cg_max_iter = 2000
preconditioner = "auto"
ic0_chunk = 0

[run]
strain = 2.0
sample_from = 2.0

[output]
data_every = 0.01
frame_every = 0.05
checkpoint_every = 0.5
stress_parts = "per_force"
stress_parts_tol = 0
)TOML";

const std::string& default_scene_toml() {
  static const std::string s(kDefaultScene);
  return s;
}

const char* control_name(Control c) { return c == Control::Stress ? "stress" : "rate"; }
const char* lubrication_name(LubModel m) {
  return m == LubModel::None ? "none" : m == LubModel::Normal ? "normal" : "tangential";
}
const char* friction_name(FrictionModel m) {
  return m == FrictionModel::None ? "none" : m == FrictionModel::Coulomb ? "coulomb" : "infinite";
}
const char* integrator_name(Integrator i) {
  return i == Integrator::Euler ? "euler" : "predictor_corrector";
}

std::string format_real(double x) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, x);  // shortest text that reads back to x
  std::string s(buf, r.ptr);
  if (s.find_first_of(".eEni") == std::string::npos) s += ".0";
  return s;
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

enum class Kind { Int, Real, Bool, Str, Enum, Seed };

struct KeyDef {
  std::string section, key, doc;
  Kind kind;
  int SimParams::*ip = nullptr;
  double SimParams::*dp = nullptr;
  bool SimParams::*bp = nullptr;
  std::string SimParams::*sp = nullptr;
  std::vector<std::string> choices;              // Enum / restricted strings
  std::function<int(const SimParams&)> eget;     // Enum: index into choices
  std::function<void(SimParams&, int)> eset;
  double lo = -kInf, hi = kInf;
  bool lo_open = false, hi_open = false;
  bool emit_if_empty = true;  // strings: emit "" too
  bool term = false;          // Real key of a registered force term (src/terms.hpp), not a member
};

// A Real key's value: a SimParams member, or a registered force term's value.
double real_of(const SimParams& p, const KeyDef& d) {
  return d.term ? term_value(p, d.section, d.key) : p.*(d.dp);
}
void set_real(SimParams& p, const KeyDef& d, double x) {
  if (d.term) set_term_value(p, d.section, d.key, x);
  else p.*(d.dp) = x;
}

KeyDef I(const char* s, const char* k, int SimParams::*m, double lo, double hi, const char* doc) {
  KeyDef d{s, k, doc, Kind::Int};
  d.ip = m; d.lo = lo; d.hi = hi;
  return d;
}
KeyDef R(const char* s, const char* k, double SimParams::*m, double lo, bool lo_open, double hi,
         bool hi_open, const char* doc) {
  KeyDef d{s, k, doc, Kind::Real};
  d.dp = m; d.lo = lo; d.lo_open = lo_open; d.hi = hi; d.hi_open = hi_open;
  return d;
}
KeyDef B(const char* s, const char* k, bool SimParams::*m, const char* doc) {
  KeyDef d{s, k, doc, Kind::Bool};
  d.bp = m;
  return d;
}
KeyDef E(const char* s, const char* k, std::vector<std::string> ch,
         std::function<int(const SimParams&)> g, std::function<void(SimParams&, int)> st,
         const char* doc) {
  KeyDef d{s, k, doc, Kind::Enum};
  d.choices = std::move(ch); d.eget = std::move(g); d.eset = std::move(st);
  return d;
}

// The sections in printing order: the registered force terms' sections follow [contacts].
const std::vector<std::string>& section_order() {
  static const std::vector<std::string> s = [] {
    std::vector<std::string> v = {"system", "control", "hydrodynamics", "contacts"};
    for (const auto& t : registered_term_sections()) v.push_back(t.section);
    for (const char* n : {"conventions", "integration", "solver", "run", "output"}) v.push_back(n);
    return v;
  }();
  return s;
}

const std::vector<KeyDef>& key_table() {
  static const std::vector<KeyDef> t = [] {
    std::vector<KeyDef> v;
    using P = SimParams;
    // system
    {
      KeyDef d = I("system", "dimension", &P::dim, 2, 3, "2 (monolayer in the x-z plane) or 3");
      v.push_back(d);
    }
    v.push_back(I("system", "N", &P::N, 2, 100000000, "number of particles (>= 2)"));
    v.push_back(R("system", "size_ratio", &P::size_ratio, 1, false, 100, false,
                  "a_large / a_small (>= 1); a_small = 1 is the length unit"));
    v.push_back(R("system", "large_share", &P::large_share, 0, false, 1, false,
                  "share of phi carried by the large particles, in [0, 1]"));
    v.push_back(R("system", "phi", &P::phi, 0, true, 1, true,
                  "area (2D) or volume (3D) fraction, in (0, 1)"));
    {
      KeyDef d{"system", "seed", "seed of the initial configuration generator (integer >= 0)",
               Kind::Seed};
      v.push_back(d);
    }
    {
      KeyDef d{"system", "init_file",
               "initial configuration instead of the generator: our HDF5 trajectory (last frame) "
               "or an LF_DEM configuration .dat; relative to the scene file; dimension, N, phi, "
               "size_ratio and large_share then come from the file; \"\" = generate",
               Kind::Str};
      d.sp = &P::init_file;
      v.push_back(d);
    }
    // control
    v.push_back(E("control", "mode", {"stress", "rate"},
                  [](const P& p) { return p.control == Control::Stress ? 0 : 1; },
                  [](P& p, int i) { p.control = i == 0 ? Control::Stress : Control::Rate; },
                  "\"stress\" (imposed sigma/sigma0) or \"rate\" (imposed gammadot/gammadot0)"));
    v.push_back(R("control", "value", &P::control_value, 0, true, kInf, true,
                  "sigma/sigma0 (stress control) or gammadot/gammadot0 (rate control), > 0"));
    v.push_back(I("control", "jam_steps", &P::jam_steps, 0, 100000000,
                  "stress control: stop as shear jammed after this many consecutive steps with "
                  "gammadot <= 0 (integrated as is until then), >= 0; 0 = at the first"));
    // hydrodynamics
    v.push_back(E("hydrodynamics", "lubrication", {"none", "normal", "tangential"},
                  [](const P& p) { return (int)p.lubrication; },
                  [](P& p, int i) { p.lubrication = (LubModel)i; },
                  "lubrication model: \"none\", \"normal\" (1/xi squeeze only) or "
                  "\"tangential\" (plus log(1/xi) shear modes)"));
    v.push_back(R("hydrodynamics", "delta", &P::lub_delta, 0, true, 1, true,
                  "gap regularisation delta (LF_DEM lub_reduce_parameter), in (0, 1)"));
    v.push_back(R("hydrodynamics", "max_gap", &P::lub_max_gap, 0, true, kInf, true,
                  "outer lubrication cut-off xi_max (LF_DEM lub_max_gap), > 0"));
    v.push_back(R("hydrodynamics", "sd_coeff", &P::sd_coeff, 0, true, kInf, true,
                  "Stokes drag coefficient (LF_DEM sd_coeff), > 0"));
    // contacts
    v.push_back(E("contacts", "friction", {"none", "coulomb", "infinite"},
                  [](const P& p) {
                    return p.friction == FrictionModel::None      ? 0
                           : p.friction == FrictionModel::Coulomb ? 1
                                                                  : 2;
                  },
                  [](P& p, int i) {
                    p.friction = i == 0   ? FrictionModel::None
                                 : i == 1 ? FrictionModel::Coulomb
                                          : FrictionModel::Infinite;
                  },
                  "friction model: \"none\" (0), \"coulomb\" (1, mu finite) or \"infinite\" "
                  "(3, always static)"));
    v.push_back(R("contacts", "mu", &P::mu, 0, false, kInf, true,
                  "static friction coefficient mu_s, >= 0"));
    v.push_back(R("contacts", "mu_dynamic", &P::mu_dynamic, -kInf, true, kInf, true,
                  "dynamic friction coefficient mu_d; < 0 means equal to mu"));
    v.push_back(R("contacts", "kn", &P::kn, 0, true, kInf, true,
                  "normal contact stiffness, F_R/a_s units, > 0"));
    v.push_back(R("contacts", "kt", &P::kt, 0, false, kInf, true,
                  "tangential contact stiffness, >= 0"));
    v.push_back(R("contacts", "kr", &P::kr, 0, false, kInf, true,
                  "rolling stiffness, >= 0 (0 = rolling resistance off)"));
    v.push_back(R("contacts", "mu_rolling", &P::mu_rolling, 0, false, kInf, true,
                  "rolling friction coefficient, >= 0"));
    v.push_back(R("contacts", "relaxation_time", &P::contact_relaxation_time, -kInf, true, kInf,
                  true, "normal contact relaxation time t_n (t* units); <= 0: c_n = 1/delta"));
    v.push_back(R("contacts", "relaxation_time_tan", &P::contact_relaxation_time_tan, -kInf, true,
                  kInf, true,
                  "tangential relaxation time t_t; <= 0 with lubrication: c_t = ln(1/delta)"));
    // the registered force terms' own sections (kernels/terms/), e.g. [repulsion]
    for (const auto& t : registered_term_sections())
      for (const auto& k : t.keys) {
        KeyDef d{t.section, k.key, k.doc, Kind::Real};
        d.lo = k.lo; d.lo_open = k.lo_open; d.hi = k.hi; d.hi_open = k.hi_open;
        d.term = true;
        v.push_back(d);
      }
    // conventions
    v.push_back(B("conventions", "lfdem_compat", &P::lfdem_compat,
                  "true (default): LF_DEM's value for every switch below; false: the seed's formulas, "
                  "each switch settable (docs/physics.md §11)"));
    v.push_back(B("conventions", "repulsion_prefactor_lfdem", &P::repulsion_prefactor_lfdem,
                  "repulsion prefactor a_i a_j/(a_i+a_j) (LF_DEM) instead of the seed's D*"));
    v.push_back(B("conventions", "ym_in_su", &P::ym_in_su,
                  "Y^M instead of Y^H in R_SU (LF_DEM's stresslet)"));
    v.push_back(B("conventions", "approx_dashpot_torque", &P::approx_dashpot_torque,
                  "LF_DEM's approximate -R_dash U_inf dashpot torque"));
    v.push_back(B("conventions", "einstein_term", &P::einstein_term,
                  "5 phi/(6 pi) E in Sigma_RP (seed formula; LF_DEM: false)"));
    // integration
    v.push_back(E("integration", "method", {"euler", "predictor_corrector"},
                  [](const P& p) { return p.integrator == Integrator::Euler ? 0 : 1; },
                  [](P& p, int i) {
                    p.integrator = i == 0 ? Integrator::Euler : Integrator::PredictorCorrector;
                  },
                  "\"euler\" or \"predictor_corrector\""));
    v.push_back(R("integration", "disp_max", &P::disp_max, 0, true, 1, false,
                  "largest non-affine displacement per step (a_s), in (0, 1]"));
    v.push_back(E("integration", "dt_rule", {"disp_max", "local_error"},
                  [](const P& p) { return p.dt_rule == DtRule::DispMax ? 0 : 1; },
                  [](P& p, int i) { p.dt_rule = i == 0 ? DtRule::DispMax : DtRule::LocalError; },
                  "\"disp_max\" (dt = disp_max / fastest non-affine velocity) or \"local_error\" "
                  "(Euler only: dt keeps the step's local position error near local_error_tol, "
                  "disp_max still caps the displacement per step)"));
    v.push_back(B("integration", "dt_slide_lag", &P::dt_slide_lag,
                  "disp_max rule: bound the step by the contacts' sliding speed of the previous "
                  "evaluation, as LF_DEM does (its sliding speed is updated while a step moves), "
                  "instead of the current one (false: the displacement bound holds at every step); "
                  "`lfdem convert` of an LF_DEM parameter file sets true. Biased at low stress "
                  "(phi 0.70, sigma/sigma0 1: <Z> 25 % low at disp_max 1e-3; perf/bias/README.md)"));
    v.push_back(R("integration", "local_error_tol", &P::local_error_tol, 0, true, 1, false,
                  "dt_rule = \"local_error\": target local position error per step (a_s), in (0, 1]"));
    v.push_back(R("integration", "dt_min", &P::dt_min, 0, false, kInf, true,
                  "lower clamp of dt, >= 0 (0 = none)"));
    v.push_back(R("integration", "dt_max", &P::dt_max, 0, false, kInf, true,
                  "upper clamp of dt, >= 0 (0 = none)"));
    v.push_back(R("integration", "max_overlap_abort", &P::max_overlap_abort, 0, true, kInf, true,
                  "stop the run when the max reduced overlap exceeds this, > 0"));
    // solver
    v.push_back(R("solver", "cg_tol", &P::cg_tol, 0, true, 1, true,
                  "CG relative residual tolerance, in (0, 1)"));
    v.push_back(R("solver", "cg_tol_start", &P::cg_tol_start, 0, true, 1, true,
                  "CG tolerance of the starting configuration's evaluation (its strain-0 row, no "
                  "warm start), in (0, 1); the tighter of it and cg_tol is used"));
    v.push_back(R("solver", "cg_rate_error", &P::cg_rate_error, 0, false, 1, true,
                  "stress control: the shear rate's error budget, in [0, 1). Each step's solve runs to "
                  "tolerance cg_rate_error / (1 + A), clamped to [cg_tol, cg_tol_max], where A = "
                  "|sigma_RI| / (sigma - sigma_RI) of the previous step (sigma_RI: the xz stress of the "
                  "rate-independent column, which gamma_dot = (sigma - sigma_RI) / sigma_RP amplifies A "
                  "times): loose where contacts carry little of the stress, cg_tol near jamming. 0: every "
                  "solve at cg_tol. A scene that sets cg_tol but neither this nor cg_tol_max gets 0 (a "
                  "fixed tolerance, as asked), and so does a 3D scene that does not set it. Bias "
                  "sweeps against cg_tol 1e-10 in 2D, phi 0.70-0.78: perf/bias/README.md"));
    v.push_back(R("solver", "cg_tol_max", &P::cg_tol_max, 0, true, 1, true,
                  "the loosest tolerance cg_rate_error's rule may use, in (0, 1); at or below cg_tol "
                  "the rule is off"));
    v.push_back(I("solver", "cg_max_iter", &P::cg_max_iter, 1, 100000000,
                  "CG iteration limit, >= 1"));
    v.push_back(I("solver", "cg_guess_history", &P::cg_guess_history, 0, 4,
                  "the CG initial guess of the rate-independent column (under rate control the one "
                  "column) and of the per-force stress groups' solves of written rows: the "
                  "least-squares combination of its last cg_guess_history solutions, "
                  "each with the operator product its own solve ended with; 0 or 1: the last "
                  "solution. The same stopping rule either way, so the same accuracy; fewer "
                  "iterations where the solution oscillates from step to step (perf/README.md "
                  "\"Session 15\"), 0-4"));
    v.push_back(E("solver", "preconditioner", {"auto", "block_jacobi", "ic0"},
                  [](const P& p) { return (int)p.preconditioner; },
                  [](P& p, int i) { p.preconditioner = (Preconditioner)i; },
                  "\"auto\" (block IC(0) on CPU backends, block Jacobi on GPUs), \"block_jacobi\" or "
                  "\"ic0\" (block incomplete Cholesky)"));
    v.push_back(I("solver", "ic0_chunk", &P::ic0_chunk, 0, 1000000000,
                  "at least this many particles per IC(0) domain: with more than one thread the "
                  "particles are split into up to 64 domains (a power of two) whose interiors are "
                  "factored and swept in parallel, a separator of the particles coupling two domains "
                  "after them (every coupling kept); one domain on one thread. 0 (auto): min(1000, "
                  "N/2), two domains or more on two threads (perf/README.md \"Session 16\"), >= 0"));
    v.push_back(B("solver", "ic0_local_pivots", &P::ic0_local_pivots,
                  "IC(0) breakdown: a pivot block that is not positive definite is replaced by its "
                  "row's own diagonal block of R (the preconditioner stays SPD; one factorisation "
                  "per step). false: the whole factorisation is redone with a diagonal shift of "
                  "1e-3, 1e-2, 1e-1, 1 until it succeeds (perf/README.md \"Session 14\")"));
    v.push_back(B("solver", "columns_apart", &P::columns_apart,
                  "stress control: solve the two right-hand sides (rate-independent, "
                  "rate-proportional) as two one-column CGs, each stopping at its own convergence; "
                  "where the step runs on one host thread ([run].serial_below) but two or more "
                  "threads were given, side by side, one thread each, with no synchronisation until "
                  "both are done, else one after the other; bitwise the result of solving them "
                  "together (perf/README.md \"Session 14\", \"Session 15\"). false: together, "
                  "both columns through every iteration"));
    v.push_back(B("solver", "cg_team", &P::cg_team,
                  "where the step runs on two or more host threads (OpenMP): the solve phase (the "
                  "initial guess, the CG solves, the drift removal), the IC(0) factorisation, the "
                  "resistance operator's build, the pair forces with their gather, the velocities with "
                  "the contact statistics, the histories with the move, and the pair geometry with the "
                  "contact states each in one parallel region, the threads sharing their "
                  "row loops with a spin barrier after each (a Kokkos region per loop costs a fork and "
                  "a join), the solve phase's sums added in Kokkos Serial's order, so the solve gives "
                  "the same result on any thread count (perf/README.md \"Session 16\", \"Session "
                  "19\", \"Session 20\"); on one host thread the solve phase and the last four "
                  "groups run as a team of one (their loops inline, without a Kokkos dispatch each, View copies "
                  "untracked; \"Session 21\"). false: a Kokkos parallel region per loop"));
    // run
    v.push_back(R("run", "strain", &P::strain_end, 0, true, kInf, true,
                  "total strain to run, > 0"));
    v.push_back(R("run", "sample_from", &P::sample_from, 0, false, kInf, true,
                  "start of the steady-state window (strain), >= 0: the run summary's means and, by "
                  "default, `lfdem analyze` sample strain >= this (2 as the paper); a run that ends "
                  "before it has no sampled window"));
    {
      KeyDef d{"run", "backend", "\"default\" (OpenMP/CUDA build) or \"serial\"", Kind::Str};
      d.sp = &P::backend;
      d.choices = {"default", "serial"};
      v.push_back(d);
    }
    v.push_back(I("run", "serial_below", &P::serial_below, 0, 1000000000,
                  "with backend = \"default\" on a host build (OpenMP), `lfdem run` runs systems of "
                  "fewer particles on one thread (Kokkos Serial): two threads were measured slower "
                  "than one at N = 150 and faster at 300 and 500 (with [solver] cg_team), and Serial "
                  "~12 % faster than one OpenMP thread, which is why a run given one thread also runs "
                  "on Serial at any N (perf/README.md \"Session 16\"); 0 = never, OpenMP on any thread "
                  "count"));
    v.push_back(E("run", "adapt_threads", {"auto", "always", "off"},
                  [](const P& p) { return (int)p.adapt_threads; },
                  [](P& p, int i) { p.adapt_threads = (AdaptThreads)i; },
                  "`lfdem run` with a multi-threaded host step (OpenMP): while other processes hold "
                  "the cores its threads need (they wait, and get at most 1.65 cores: on 2 cores one "
                  "busy process is enough), step on one thread (Kokkos Serial), and on all of them "
                  "again once the other cores are idle; measured every 0.05 s over 0.25 s on the "
                  "CPUs of the affinity mask only. Two threads beside one busy process on 2 cores "
                  "were 4.2-4.9x slower than alone, one thread 1.3-1.6x (perf/README.md \"Threads "
                  "that follow the load\"). The state carries over as in a restart; the steps "
                  "after a switch take the other backend's rounding. "
                  "\"auto\": only where no thread count was chosen (OMP_NUM_THREADS, "
                  "KOKKOS_NUM_THREADS, --kokkos-num-threads), \"always\": also there, \"off\": "
                  "never"));
    // output
    v.push_back(R("output", "data_every", &P::data_every, 0, true, kInf, true,
                  "strain between observable rows, > 0"));
    v.push_back(R("output", "frame_every", &P::frame_every, 0, true, kInf, true,
                  "strain between particle frames (+ contacts), > 0"));
    v.push_back(R("output", "checkpoint_every", &P::checkpoint_every, 0, false, kInf, true,
                  "strain between checkpoints, >= 0 (0 = only at the end / on a signal)"));
    v.push_back(E("output", "stress_parts", {"per_force", "total_velocity"},
                  [](const P& p) { return (int)p.stress_parts; },
                  [](P& p, int i) { p.stress_parts = (StressParts)i; },
                  "stress groups of the written rows: \"per_force\" (LF_DEM's booking: each force's "
                  "x.F and the lubrication stresslet of the velocity it alone induces; hydro = the "
                  "flow-driven part; extra solves on written rows only) or \"total_velocity\" (the "
                  "stresslet of the total velocity is hydro; no dashpot group)"));
    v.push_back(R("output", "stress_parts_tol", &P::stress_parts_tol, 0, false, 1, true,
                  "CG tolerance of the per-force stress groups' solves, in [0, 1): 0 = the tolerance "
                  "of the row's own evaluation (cg_tol, or cg_rate_error's rule under stress "
                  "control; cg_tol_start on the starting row), so the split is as accurate as the "
                  "total it splits; > 0 = that tolerance on every row"));
    return v;
  }();
  return t;
}

const char* type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    default: return "nothing";
  }
}

std::string where(const std::string& source, const toml::source_region& r) {
  std::ostringstream o;
  o << source;
  if (r.begin.line > 0) o << ":" << r.begin.line << ":" << r.begin.column;
  o << ": ";
  return o.str();
}

int edit_distance(const std::string& a, const std::string& b) {
  std::vector<int> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = (int)j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = (int)i;
    for (size_t j = 1; j <= b.size(); ++j) {
      int sub = prev[j - 1] + (std::tolower(a[i - 1]) == std::tolower(b[j - 1]) ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

// "did you mean" for an unknown key in `section` ("" = top level).
std::string suggest_key(const std::string& section, const std::string& key) {
  const auto& t = key_table();
  // same section, close spelling
  int best = 1 << 30;
  std::string cand;
  for (const auto& d : t) {
    if (d.section != section) continue;
    int e = edit_distance(key, d.key);
    if (e < best) { best = e; cand = d.key; }
  }
  int limit = std::max<int>(2, (int)key.size() / 3);
  if (!cand.empty() && best <= limit) return "; did you mean '" + cand + "'?";
  // same name in another section
  for (const auto& d : t)
    if (d.key == key || edit_distance(key, d.key) <= 1)
      return "; did you mean [" + d.section + "]." + d.key + "?";
  return "";
}

std::string suggest_section(const std::string& s) {
  int best = 1 << 30;
  std::string cand;
  for (const auto& n : section_order()) {
    int e = edit_distance(s, n);
    if (e < best) { best = e; cand = n; }
  }
  if (best <= std::max<int>(2, (int)s.size() / 3)) return "; did you mean [" + cand + "]?";
  std::string all;
  for (const auto& n : section_order()) all += (all.empty() ? "" : ", ") + std::string("[") + n + "]";
  return "; known sections: " + all;
}

std::string range_text(const KeyDef& d) {
  std::ostringstream o;
  bool has_lo = std::isfinite(d.lo), has_hi = std::isfinite(d.hi);
  if (has_lo && has_hi)
    o << "in " << (d.lo_open ? "(" : "[") << d.lo << ", " << d.hi << (d.hi_open ? ")" : "]");
  else if (has_lo)
    o << (d.lo_open ? "> " : ">= ") << d.lo;
  else if (has_hi)
    o << (d.hi_open ? "< " : "<= ") << d.hi;
  return o.str();
}

std::string join_choices(const std::vector<std::string>& c) {
  std::string s;
  for (size_t i = 0; i < c.size(); ++i) s += (i ? ", \"" : "\"") + c[i] + "\"";
  return s;
}

[[noreturn]] void fail(const std::string& pre, const KeyDef& d, const std::string& what) {
  throw InputError(pre + "[" + d.section + "]." + d.key + " " + what);
}

void set_key(SimParams& p, const KeyDef& d, const toml::node& n, const std::string& pre,
             const std::string& base_dir, bool check_files) {
  switch (d.kind) {
    case Kind::Int:
    case Kind::Seed: {
      if (!n.is_integer())
        fail(pre, d, std::string("must be an integer, got ") + type_name(n));
      long long x = n.as_integer()->get();
      if (d.kind == Kind::Seed) {
        if (x < 0) fail(pre, d, "= " + std::to_string(x) + " is out of range: must be >= 0");
        p.seed = (std::uint64_t)x;
        return;
      }
      if (d.key == "dimension" && x != 2 && x != 3)
        fail(pre, d, "= " + std::to_string(x) + " is out of range: must be 2 or 3");
      if ((double)x < d.lo || (double)x > d.hi) {
        std::ostringstream o;
        o << "= " << x << " is out of range: must be in [" << (long long)d.lo << ", "
          << (long long)d.hi << "]";
        fail(pre, d, o.str());
      }
      p.*(d.ip) = (int)x;
      return;
    }
    case Kind::Real: {
      if (!n.is_number()) fail(pre, d, std::string("must be a number, got ") + type_name(n));
      double x = n.is_integer() ? (double)n.as_integer()->get() : n.as_floating_point()->get();
      if (!std::isfinite(x)) fail(pre, d, "must be finite, got " + format_real(x));
      bool bad = (x < d.lo) || (d.lo_open && x == d.lo) || (x > d.hi) || (d.hi_open && x == d.hi);
      if (bad) fail(pre, d, "= " + format_real(x) + " is out of range: must be " + range_text(d));
      set_real(p, d, x);
      return;
    }
    case Kind::Bool:
      if (!n.is_boolean())
        fail(pre, d, std::string("must be true or false, got ") + type_name(n));
      p.*(d.bp) = n.as_boolean()->get();
      return;
    case Kind::Str: {
      if (!n.is_string()) fail(pre, d, std::string("must be a string, got ") + type_name(n));
      std::string s = n.as_string()->get();
      if (!d.choices.empty() &&
          std::find(d.choices.begin(), d.choices.end(), s) == d.choices.end())
        fail(pre, d, "= \"" + s + "\" is not one of " + join_choices(d.choices));
      if (d.key == "init_file" && !s.empty() && check_files) {
        if (s[0] != '/' && !base_dir.empty()) s = base_dir + "/" + s;
        struct stat st;
        if (::stat(s.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
          fail(pre, d, "= \"" + n.as_string()->get() + "\": " + s + " is a directory, not a configuration file");
        std::ifstream f(s);
        if (!f) fail(pre, d, "= \"" + n.as_string()->get() + "\": cannot open file " + s);
        char buf[PATH_MAX];
        if (::realpath(s.c_str(), buf)) s = buf;
      }
      p.*(d.sp) = s;
      return;
    }
    case Kind::Enum: {
      if (!n.is_string()) fail(pre, d, std::string("must be a string, got ") + type_name(n));
      std::string s = n.as_string()->get();
      auto it = std::find(d.choices.begin(), d.choices.end(), s);
      if (it == d.choices.end())
        fail(pre, d, "= \"" + s + "\" is not one of " + join_choices(d.choices));
      d.eset(p, (int)(it - d.choices.begin()));
      return;
    }
  }
}

}  // namespace

namespace {
// "[sec].key" -> the message prefix of where it was set ("FILE:LINE:COL: " or "--set ...: ")
using KeyLines = std::map<std::string, std::string>;
void validate_impl(const SimParams& p, const std::string& source, const KeyLines& lines,
                   bool with_configuration = false) {
  auto at = [&](const std::string& key) {
    auto it = lines.find(key);
    if (it == lines.end()) return source + ": ";
    return it->second;
  };
  const std::string pre = source + ": ";
  for (const auto& d : key_table()) {
    if (d.kind == Kind::Real) {
      double x = real_of(p, d);
      bool bad = !std::isfinite(x) || (x < d.lo) || (d.lo_open && x == d.lo) || (x > d.hi) ||
                 (d.hi_open && x == d.hi);
      if (bad)
        throw InputError(at("[" + d.section + "]." + d.key) + "[" + d.section + "]." + d.key + " = " + format_real(x) +
                         " is out of range: must be " + range_text(d));
    } else if (d.kind == Kind::Int) {
      int x = p.*(d.ip);
      if ((double)x < d.lo || (double)x > d.hi)
        throw InputError(at("[" + d.section + "]." + d.key) + "[" + d.section + "]." + d.key + " = " + std::to_string(x) +
                         " is out of range");
    }
  }
  if (p.dim != 2 && p.dim != 3) throw InputError(pre + "[system].dimension must be 2 or 3");
  if (p.N < 2) throw InputError(pre + "[system].N must be >= 2");
  if (!(p.phi > 0 && p.phi < 1)) throw InputError(pre + "[system].phi must be in (0, 1)");
  if (!(p.kn > 0)) throw InputError(pre + "[contacts].kn must be > 0");
  if (p.dt_max > 0 && p.dt_min > p.dt_max)
    throw InputError(at("[integration].dt_min") + "[integration].dt_min = " + format_real(p.dt_min) +
                     " exceeds dt_max = " + format_real(p.dt_max));
  if (p.dt_rule == DtRule::LocalError && p.integrator != Integrator::Euler)
    throw InputError(at("[integration].dt_rule") + "[integration].dt_rule = \"local_error\" needs "
                     "[integration].method = \"euler\" (its error estimate is the Euler step's)");
  if (p.mu_dynamic >= 0 && p.mu_dynamic > p.mu && p.friction == FrictionModel::Coulomb)
    throw InputError(at("[contacts].mu_dynamic") + "[contacts].mu_dynamic = " + format_real(p.mu_dynamic) +
                     " exceeds mu = " + format_real(p.mu));
  if (p.backend != "default" && p.backend != "serial")
    throw InputError(pre + "[run].backend = \"" + p.backend + "\" is not one of \"default\", \"serial\"");
  if (!with_configuration && p.init_file.empty() && p.phi > generator_phi_max(p.dim))
    throw InputError(at("[system].phi") + "[system].phi = " + format_real(p.phi) +
                     " is above what the generator can pack without overlaps in " +
                     std::to_string(p.dim) + "D (max " + format_real(generator_phi_max(p.dim)) +
                     "); give a denser configuration as [system].init_file instead");
  if (p.contact_relaxation_time_tan > 0 && p.lubrication != LubModel::None &&
      !(p.friction == FrictionModel::None && p.lubrication != LubModel::Tangential))
    throw InputError(at("[contacts].relaxation_time_tan") + "[contacts].relaxation_time_tan = " +
                     format_real(p.contact_relaxation_time_tan) + " > 0 is not allowed with "
                     "[hydrodynamics].lubrication = \"" + lubrication_name(p.lubrication) +
                     "\" (the tangential dashpot then takes the lubrication value ln(1/delta)); "
                     "set it to 0, or lubrication = \"none\"");
  if (p.lubrication == LubModel::Tangential && !(p.lub_max_gap < 1))
    throw InputError(at("[hydrodynamics].max_gap") + "[hydrodynamics].max_gap = " + format_real(p.lub_max_gap) +
                     " must be < 1 with lubrication = \"tangential\" (its resistance functions)");
  if (p.lfdem_compat && (!p.repulsion_prefactor_lfdem || !p.ym_in_su || !p.approx_dashpot_torque ||
                         p.einstein_term))
    throw InputError(pre + "[conventions].lfdem_compat = true but a convention switch has a "
                           "non-LF_DEM value");
}
}  // namespace

void validate_params(const SimParams& p, const std::string& source, bool with_configuration) {
  validate_impl(p, source, KeyLines{}, with_configuration);
}

namespace {
const KeyDef* find_key(const std::string& section, const std::string& key) {
  for (const auto& e : key_table())
    if (e.section == section && e.key == key) return &e;
  return nullptr;
}
bool known_section(const std::string& s) {
  return std::find(section_order().begin(), section_order().end(), s) != section_order().end();
}
std::string trim(const std::string& s) {
  auto b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}
}  // namespace

SceneOverride parse_override(const std::string& text) {
  const std::string pre = "--set " + text + ": ";
  auto eq = text.find('=');
  if (eq == std::string::npos)
    throw InputError(pre + "expected section.key=value (e.g. --set system.phi=0.74)");
  std::string path = trim(text.substr(0, eq)), value = trim(text.substr(eq + 1));
  if (path.size() > 2 && path[0] == '[') {  // also "[section].key"
    auto rb = path.find(']');
    if (rb != std::string::npos) path = path.substr(1, rb - 1) + path.substr(rb + 1);
  }
  auto dot = path.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == path.size())
    throw InputError(pre + "expected section.key=value (e.g. --set system.phi=0.74), got key '" +
                     path + "'");
  SceneOverride o;
  o.text = text;
  o.section = path.substr(0, dot);
  o.key = path.substr(dot + 1);
  o.value = value;
  if (!known_section(o.section))
    throw InputError(pre + "unknown section [" + o.section + "]" + suggest_section(o.section));
  if (!find_key(o.section, o.key))
    throw InputError(pre + "unknown key '" + o.key + "' in [" + o.section + "]" +
                     suggest_key(o.section, o.key));
  if (value.empty()) throw InputError(pre + "no value after '='");
  return o;
}

SimParams parse_scene(const std::string& text, const std::string& source,
                      const std::string& base_dir, bool check_files,
                      const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(where(source, e.source()) + "TOML syntax error: " +
                     std::string(e.description()));
  }
  SimParams p;
  // explicit convention switches, to detect a conflict with lfdem_compat
  std::vector<std::pair<const KeyDef*, std::string>> conv_set;
  KeyLines lines;
  auto apply = [&](const KeyDef& d, const toml::node& n, const std::string& pre,
                   const std::string& dir) {
    set_key(p, d, n, pre, dir, check_files);
    lines["[" + d.section + "]." + d.key] = pre;
    if (d.section == "conventions" && d.key != "lfdem_compat") conv_set.push_back({&d, pre});
  };

  for (auto&& [skey, snode] : root) {
    std::string sname(skey.str());
    if (!snode.is_table()) {
      std::string hint = suggest_key("", sname);
      throw InputError(where(source, skey.source()) + "key '" + sname +
                       "' outside of a section" + (hint.empty() ? suggest_section(sname) : hint));
    }
    if (!known_section(sname))
      throw InputError(where(source, skey.source()) + "unknown section [" + sname + "]" +
                       suggest_section(sname));
    for (auto&& [kkey, knode] : *snode.as_table()) {
      std::string kname(kkey.str());
      const KeyDef* d = find_key(sname, kname);
      if (!d)
        throw InputError(where(source, kkey.source()) + "unknown key '" + kname + "' in [" +
                         sname + "]" + suggest_key(sname, kname));
      apply(*d, knode, where(source, knode.source().begin.line > 0 ? knode.source() : kkey.source()),
            base_dir);
    }
  }
  // --set overrides, after the file, in order; a relative init_file is taken from the
  // current directory (where the command line was typed)
  for (const auto& text : overrides) {
    SceneOverride o = parse_override(text);
    const std::string pre = "--set " + o.text + ": ";
    toml::table t;
    bool parsed = false;
    try {
      t = toml::parse("v = " + o.value, std::string_view("--set"));
      parsed = t.contains("v");
    } catch (const toml::parse_error&) {
    }
    // a bare word (rate, tangential, a path) is taken as a string
    if (!parsed || (!t["v"].is_value())) {
      if (o.value.find_first_of("\"'[]{}") != std::string::npos)
        throw InputError(pre + "cannot read the value '" + o.value + "' (a TOML value: a number, "
                         "true/false, a quoted string or a bare word)");
      t = toml::table{};
      t.insert("v", o.value);
    }
    apply(*find_key(o.section, o.key), *t.get("v"), pre, "");
  }
  if (!p.lfdem_compat) {
    // lfdem_compat = false: the seed's value for every switch the scene did not set
    SimParams seed;
    seed.apply_seed_conventions();
    for (const auto& d : key_table())
      if (d.section == "conventions" && d.key != "lfdem_compat" &&
          std::none_of(conv_set.begin(), conv_set.end(), [&](const auto& c) { return c.first == &d; }))
        p.*(d.bp) = seed.*(d.bp);
  } else {
    SimParams ref = p;
    ref.apply_lfdem_compat();
    for (auto& [d, pre] : conv_set)
      if (p.*(d->bp) != ref.*(d->bp))
        throw InputError(pre + "[conventions]." + d->key + " = " +
                         (p.*(d->bp) ? "true" : "false") +
                         " contradicts [conventions].lfdem_compat = true, the default (LF_DEM's "
                         "value is " + (ref.*(d->bp) ? "true" : "false") + "); set "
                         "[conventions].lfdem_compat = false to choose the switches one by one");
    p.apply_lfdem_compat();
  }
  // a scene that fixes cg_tol and says nothing of the rule gets that tolerance for every solve
  // (scenes written before cg_rate_error existed resume as they ran); in 3D the rule is off
  // unless asked for (its bias sweeps are 2D: perf/bias/README.md)
  if (!lines.count("[solver].cg_rate_error") &&
      ((lines.count("[solver].cg_tol") && !lines.count("[solver].cg_tol_max")) || p.dim == 3))
    p.cg_rate_error = 0;
  // a resolved scene (every key: what lfdem writes into checkpoints and sweep folders) without
  // one of these keys was written before it existed: it resumes as it ran (IC(0) with shifts;
  // CG from the last solution alone; CG's row loops as Kokkos regions; its threads throughout)
  if (text.rfind("# Resolved lfdem scene:", 0) == 0) {
    if (!lines.count("[solver].ic0_local_pivots")) p.ic0_local_pivots = false;
    if (!lines.count("[solver].cg_guess_history")) p.cg_guess_history = 0;
    if (!lines.count("[solver].cg_team")) p.cg_team = false;
    if (!lines.count("[run].adapt_threads")) p.adapt_threads = AdaptThreads::Off;
  }
  validate_impl(p, source, lines);
  return p;
}

SimParams load_scene_file(const std::string& path, const std::vector<std::string>& overrides) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) throw InputError(path + ": cannot open scene file (no such file)");
  if (S_ISDIR(st.st_mode)) throw InputError(path + ": is a directory, not a scene file");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path + ": cannot open scene file");
  std::stringstream ss;
  ss << f.rdbuf();
  if (ss.str().find_first_not_of(" \t\r\n") == std::string::npos)
    throw InputError(path + ": empty scene file (an empty scene would silently start the full "
                            "default run; run without a SCENE for that, or see lfdem scene --keys)");
  std::string dir;
  auto slash = path.find_last_of('/');
  if (slash != std::string::npos) dir = path.substr(0, slash);
  return parse_scene(ss.str(), path, dir, true, overrides);
}

std::string scene_to_toml(const SimParams& p) {
  std::ostringstream o;
  o << "# Resolved lfdem scene: every key with its value (lfdem scene --keys describes them).\n";
  for (const auto& sec : section_order()) {
    o << "\n[" << sec << "]\n";
    for (const auto& d : key_table()) {
      if (d.section != sec) continue;
      o << d.key << " = ";
      switch (d.kind) {
        case Kind::Int: o << p.*(d.ip); break;
        case Kind::Seed: o << (long long)p.seed; break;
        case Kind::Real: o << format_real(real_of(p, d)); break;
        case Kind::Bool: o << (p.*(d.bp) ? "true" : "false"); break;
        case Kind::Str: {
          // TOML basic string with escapes
          o << '"';
          for (char c : p.*(d.sp)) {
            if (c == '"' || c == '\\') o << '\\' << c;
            else if ((unsigned char)c < 0x20) {
              char b[8];
              std::snprintf(b, sizeof b, "\\u%04x", (unsigned)(unsigned char)c);
              o << b;
            } else o << c;
          }
          o << '"';
          break;
        }
        case Kind::Enum: o << '"' << d.choices[d.eget(p)] << '"'; break;
      }
      o << "\n";
    }
  }
  return o.str();
}

std::string scene_key_reference() {
  std::ostringstream o;
  SimParams def;
  for (const auto& sec : section_order()) {
    o << "[" << sec << "]\n";
    for (const auto& d : key_table()) {
      if (d.section != sec) continue;
      const char* ty = d.kind == Kind::Int || d.kind == Kind::Seed ? "integer"
                       : d.kind == Kind::Real                      ? "float"
                       : d.kind == Kind::Bool                      ? "boolean"
                                                                   : "string";
      std::string defv;
      switch (d.kind) {
        case Kind::Int: defv = std::to_string(def.*(d.ip)); break;
        case Kind::Seed: defv = std::to_string(def.seed); break;
        case Kind::Real: defv = format_real(real_of(def, d)); break;
        case Kind::Bool: defv = def.*(d.bp) ? "true" : "false"; break;
        case Kind::Str: defv = "\"" + def.*(d.sp) + "\""; break;
        case Kind::Enum: defv = "\"" + d.choices[d.eget(def)] + "\""; break;
      }
      char line[96];
      std::snprintf(line, sizeof line, "  %-26s %-8s default %s", d.key.c_str(), ty, defv.c_str());
      o << line << "\n      " << d.doc << "\n";
    }
  }
  return o.str();
}

}  // namespace lfdem
