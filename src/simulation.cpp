// lfdem::Simulation (src/simulation.hpp): the facade over SimImpl<Exec, DIM> (src/sim/), and the
// factory that picks the execution space and the dimension.
#include "src/simulation.hpp"

#include "src/sim/sim_impl.hpp"

namespace lfdem {

namespace {
using detail::SimImpl;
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

}  // namespace

Simulation::Simulation(const SimParams& p, const InitialConfig& c) {
  if (p.dim == 2) impl_ = make_dim<2>(p, c);
  else if (p.dim == 3) impl_ = make_dim<3>(p, c);
  else throw InputError("dim must be 2 or 3, got " + std::to_string(p.dim));
}
Simulation::Simulation(const SimParams& p, const RestartState& s) {
  if (p.dim == 2) impl_ = make_dim<2>(p, s);
  else if (p.dim == 3) impl_ = make_dim<3>(p, s);
  else throw InputError("dim must be 2 or 3, got " + std::to_string(p.dim));
}
Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

void Simulation::step() { impl_->step(); }
void Simulation::set_next_stop_strain(double s) { impl_->set_next_stop_strain(s); }
double Simulation::strain() const { return impl_->strain(); }
double Simulation::time() const { return impl_->time(); }
long Simulation::steps() const { return impl_->steps(); }
const Observables& Simulation::observables() const { return impl_->observables(); }
Observables Simulation::output_observables() { return impl_->output_observables(); }
void Simulation::snapshot(HostFrame& f) const { impl_->snapshot(f); }
void Simulation::export_state(RestartState& s) const { impl_->export_state(s); }
void Simulation::import_state(const RestartState& s) { impl_->import_state(s); }
std::string Simulation::active_terms() const { return impl_->active_terms(); }
const SimParams& Simulation::params() const { return impl_->params(); }
const PhaseTimes& Simulation::phase_times() const { return impl_->phase_times(); }
void Simulation::reset_phase_times() { impl_->reset_phase_times(); }

}  // namespace lfdem

