// lfdem::Simulation (src/simulation.hpp): the facade over SimImpl<Exec, DIM> (src/sim/), and the
// factory that picks the execution space and the dimension.
#include "src/simulation.hpp"

#include "src/sim/sim_impl.hpp"

#include "src/memory_estimate.hpp"

#include <exception>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace lfdem {

namespace {
using detail::SimImpl;

// Whether a simulation of these parameters steps on Kokkos Serial beside an OpenMP pool of
// several threads, with no host tasks of its own: [run] adapt_threads' one-thread mode, a
// run below [run] serial_below. Its calls then run inside a one-thread OpenMP region
// (one_thread below), so that what Kokkos itself launches on the default host space (the
// initialisation of every new View, deep_copy fills, host copies over 80 KB) runs inline on
// this thread (Kokkos' OpenMP backend runs a parallel_for inline inside a parallel region)
// instead of waking the pool: beside another process a woken pool thread may be descheduled,
// and the region waits for it (the IC(0) phase's one fill per step took 42 % of the step
// instead of 12 %, perf/README.md "Threads that follow the load").
bool serial_beside_pool(const SimParams& p) {
#if defined(_OPENMP) && defined(KOKKOS_ENABLE_OPENMP)
  return p.backend == "serial" && p.host_task_threads <= 1 && Kokkos::OpenMP().concurrency() > 1;
#else
  (void)p;
  return false;
#endif
}
template <class F>
void one_thread(bool on, F&& f) {
#ifdef _OPENMP
  if (on && omp_get_level() == 0) {
    std::exception_ptr err;
#pragma omp parallel num_threads(1)
    {
      try {
        f();
      } catch (...) {
        err = std::current_exception();
      }
    }
    if (err) std::rethrow_exception(err);
    return;
  }
#else
  (void)on;
#endif
  f();
}
template <int DIM, class Source>
std::unique_ptr<SimulationBase> make_dim(const SimParams& p, const Source& c) {
  if (p.backend == "serial") {
#if defined(KOKKOS_ENABLE_SERIAL)
    return std::unique_ptr<SimulationBase>(new SimImpl<Kokkos::Serial, DIM>(p, c));
#else
    throw InputError("backend = \"serial\" but Kokkos was built without the Serial backend");
#endif
  }
  if (p.backend == "default" || p.backend.empty())
    return std::unique_ptr<SimulationBase>(new SimImpl<Kokkos::DefaultExecutionSpace, DIM>(p, c));
  throw InputError("backend must be \"default\" or \"serial\", got \"" + p.backend + "\"");
}
template <class Source>
std::unique_ptr<SimulationBase> make(const SimParams& p, const Source& c) {
  if (p.dim == 2) return make_dim<2>(p, c);
  if (p.dim == 3) return make_dim<3>(p, c);
  throw InputError("dim must be 2 or 3, got " + std::to_string(p.dim));
}

}  // namespace

Simulation::Simulation(const SimParams& p, const InitialConfig& c) : inline_(serial_beside_pool(p)) {
  one_thread(inline_, [&] { impl_ = make(p, c); });
}
Simulation::Simulation(const SimParams& p, const RestartState& s) : inline_(serial_beside_pool(p)) {
  one_thread(inline_, [&] { impl_ = make(p, s); });
}
Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

void Simulation::step() {
  one_thread(inline_, [&] { impl_->step(); });
}
void Simulation::set_next_stop_strain(double s) { impl_->set_next_stop_strain(s); }
double Simulation::strain() const { return impl_->strain(); }
double Simulation::time() const { return impl_->time(); }
long Simulation::steps() const { return impl_->steps(); }
const Observables& Simulation::observables() const { return impl_->observables(); }
Observables Simulation::output_observables() {
  Observables o;
  one_thread(inline_, [&] { o = impl_->output_observables(); });
  return o;
}
void Simulation::snapshot(HostFrame& f) const {
  one_thread(inline_, [&] { impl_->snapshot(f); });
}
void Simulation::export_state(RestartState& s) const {
  one_thread(inline_, [&] { impl_->export_state(s); });
}
void Simulation::import_state(const RestartState& s) {
  one_thread(inline_, [&] { impl_->import_state(s); });
}
std::string Simulation::active_terms() const { return impl_->active_terms(); }
const SimParams& Simulation::params() const { return impl_->params(); }
const PhaseTimes& Simulation::phase_times() const {
  merged_ = carried_;
  merged_.add(impl_->phase_times());
  return merged_;
}
void Simulation::reset_phase_times() {
  impl_->reset_phase_times();
  carried_ = PhaseTimes();
}
void Simulation::rebuild_on(const std::string& backend, int host_task_threads, int free_first) {
  RestartState s;
  export_state(s);
  const SimParams was = impl_->params();
  SimParams p = was;
  p.backend = backend;
  p.host_task_threads = host_task_threads;
  // the new simulation (inline_ its region flag) built from the state into `into`
  auto build = [&](const SimParams& q, std::unique_ptr<SimulationBase>& into) {
    const bool in = serial_beside_pool(q);
    one_thread(in, [&] { into = make(q, s); });
    return in;
  };
  // the new simulation is built beside the old one, which stays if it fails; where the two
  // would not fit in the memory available (twice the estimate of memory_estimate.hpp), the
  // old one goes first and, should the new one fail, is rebuilt from the same state
  const long long avail = available_memory_bytes();
  const bool room = free_first < 0 || (free_first == 0 && (avail < 0 || 2.2 * estimated_run_bytes(was) < (double)avail));
  if (room) {
    std::unique_ptr<SimulationBase> next;
    const bool in = build(p, next);
    carried_.add(impl_->phase_times());
    one_thread(inline_, [&] { impl_ = std::move(next); });  // the old one freed in its region
    inline_ = in;
    return;
  }
  carried_.add(impl_->phase_times());
  one_thread(inline_, [&] { impl_.reset(); });
  try {
    inline_ = build(p, impl_);
  } catch (...) {
    inline_ = build(was, impl_);
    throw;
  }
}

}  // namespace lfdem

