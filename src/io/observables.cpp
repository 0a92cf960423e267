// The table of observables (see observables.hpp).
#include "src/io/observables.hpp"

#include <sstream>

namespace lfdem {

namespace {
using G = std::function<double(const Observables&)>;
using S = std::function<void(Observables&, double)>;

#define LFDEM_OBS(field) [](const Observables& o) { return (double)o.field; }, [](Observables& o, double v) { o.field = v; }
#define LFDEM_OBS_INT(field, T) \
  [](const Observables& o) { return (double)o.field; }, [](Observables& o, double v) { o.field = (T)v; }

std::vector<ObservableDef> make_registry() {
  std::vector<ObservableDef> r = {
      {"strain", "1", "accumulated shear strain", "cumulated shear strain", true, LFDEM_OBS(strain)},
      {"shear_rate", "gammadot0", "shear rate (imposed under rate control, solved for under stress control)",
       "shear rate", true, LFDEM_OBS(shear_rate)},
      {"viscosity", "eta0", "relative viscosity eta_r = sigma_xz / (eta0 gammadot)", "viscosity", true,
       LFDEM_OBS(viscosity)},
      {"viscosity_contact", "eta0",
       "contact group of eta_r: springs and dashpots (x.F) + the stresslet of the velocity the springs induce "
       "(docs/interfaces.md, Stress groups)",
       "Viscosity(contact)", true, LFDEM_OBS(viscosity_contact)},
      {"viscosity_hydro", "eta0",
       "hydrodynamic group of eta_r: solvent, R_SE:E and the stresslet of the flow-driven velocity", "Viscosity(hydro)",
       true, LFDEM_OBS(viscosity_hydro)},
      {"viscosity_repulsive", "eta0", "repulsive group of eta_r: x.F of the repulsion + the stresslet of its velocity",
       "Viscosity(repulsion)", true, LFDEM_OBS(viscosity_repulsive)},
      {"N1", "eta0", "first normal stress difference over the shear rate, (sigma_xx - sigma_zz) / gammadot",
       "N1 viscosity", true, LFDEM_OBS(N1)},
      {"N2", "eta0", "second normal stress difference over the shear rate, (sigma_zz - sigma_yy) / gammadot",
       "N2 viscosity", true, LFDEM_OBS(N2)},
      {"Z", "1", "frictional contacts per particle, 2 N_frictional / N (= frictional_contact_number)", "", true,
       LFDEM_OBS(Z)},
      {"min_gap", "1", "minimum reduced gap 2h/(a_i + a_j) over interacting pairs (negative: overlap)", "min gap", true,
       LFDEM_OBS(min_gap)},
      {"max_overlap", "1", "largest reduced overlap -min(2h/(a_i + a_j)) over contacts, 0 without contacts", "", true,
       LFDEM_OBS(max_overlap)},
      {"dt", "1/gammadot0", "time step that led to this row (0 at the start)", "dt", true, LFDEM_OBS(dt)},
      {"cg_iterations", "1", "CG iterations of this evaluation, summed over its right-hand sides", "", true,
       LFDEM_OBS_INT(cg_iterations, int)},
      {"contact_number", "1", "contacts per particle, 2 N_contact / N (every contact, state >= 1)", "contact number",
       true, LFDEM_OBS(contact_number)},
      {"frictional_contact_number", "1",
       "frictional contacts per particle, 2 N_frictional / N (non-sliding and sliding, state >= 2)",
       "frictional contact number", true, LFDEM_OBS(frictional_contact_number)},
      {"n_interactions", "1", "pairs in contact or within the lubrication range (LF_DEM's interactions)",
       "number of interaction", true, LFDEM_OBS_INT(n_interactions, int)},
      {"pressure", "sigma0", "particle pressure -tr(sigma)/3 of the total stress", "particle pressure", true,
       LFDEM_OBS(pressure)},
      {"pressure_contact", "sigma0", "particle pressure of the contact group", "particle pressure contact", true,
       LFDEM_OBS(pressure_contact)},
      {"max_velocity", "a_s gammadot0", "largest non-affine velocity |U - U_inf| over particles", "max velocity", true,
       LFDEM_OBS(max_velocity)},
      {"max_angular_velocity", "gammadot0", "largest non-affine angular velocity |W - W_inf| over particles",
       "max angular velocity", true, LFDEM_OBS(max_angular_velocity)},
      {"max_tangential_displacement", "a_s", "largest tangential spring stretch |u_t| over contacts",
       "max tangential displacement", true, LFDEM_OBS(max_tangential_displacement)},
      {"energy", "F a_s",
       "LF_DEM's potential energy of springs and repulsion, by its formula and in its force unit (F_R under stress "
       "control, F_H under rate control)",
       "energy", true, LFDEM_OBS(energy)},
      {"viscosity_dashpot", "eta0", "dashpot group of eta_r: the stresslet of the velocity the dashpots' -R_dash.U_inf "
                                    "induces (0 with [output] stress_parts = \"total_velocity\")",
       "Viscosity(dashpot)", true, LFDEM_OBS(viscosity_dashpot)},
  };
  static const char* const comps[6] = {"xx", "xy", "xz", "yz", "yy", "zz"};
  for (int g = 0; g < Observables::kStressGroups; ++g)
    for (int k = 0; k < 6; ++k) {
      ObservableDef d;
      const std::string group = g == 0 ? "total" : stress_group_name(g - 1);
      d.name = "stress_" + group + "_" + comps[k];
      d.unit = "sigma0";
      d.description = std::string(comps[k]) + " component of the " + group +
                      (g == 0 ? " stress" : " group's stress (docs/interfaces.md, Stress groups)");
      d.get = [g, k](const Observables& o) { return o.stress[g][k]; };
      d.set = [g, k](Observables& o, double v) { o.stress[g][k] = v; };
      r.push_back(d);
    }
  // checkpoint-only state of the last evaluation
  r.push_back({"time", "1/gammadot0", "simulated time", "", false, LFDEM_OBS(time)});
  r.push_back({"cg_residual", "1", "largest relative CG residual of this evaluation", "", false, LFDEM_OBS(cg_residual)});
  r.push_back({"cg_tol", "1", "CG tolerance of this evaluation ([solver] cg_rate_error)", "", false, LFDEM_OBS(cg_tol)});
  r.push_back({"n_contacts", "1", "number of contacts (state >= 1)", "", false, LFDEM_OBS_INT(n_contacts, int)});
  r.push_back({"step", "1", "time steps taken", "", false, LFDEM_OBS_INT(step, long)});
  return r;
}
#undef LFDEM_OBS
#undef LFDEM_OBS_INT
}  // namespace

const std::vector<ObservableDef>& observable_registry() {
  static const std::vector<ObservableDef> r = make_registry();
  return r;
}

const ObservableDef* find_observable(const std::string& name) {
  for (const auto& d : observable_registry())
    if (d.name == name) return &d;
  return nullptr;
}

std::string observables_listing() {
  std::ostringstream o;
  o << "Observables (one row per [output].data_every, /observables/<name> of a trajectory;\n"
       "units: the reduced units of the run, stresses in sigma0, viscosities in eta0, rates in gammadot0):\n";
  for (const auto& d : observable_registry()) {
    if (!d.output) continue;
    o << "  " << d.name;
    for (size_t i = d.name.size(); i < 30; ++i) o << ' ';
    o << d.unit;
    if (!d.lfdem.empty()) o << "   (LF_DEM: " << d.lfdem << ")";
    o << "\n      " << d.description << "\n";
  }
  return o.str();
}

}  // namespace lfdem
