// LF_DEM-style data_ file from one of our trajectories (see convert.hpp).
#include <cmath>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "src/convert.hpp"
#include "src/errors.hpp"
#include "src/h5md.hpp"
#include "src/scene.hpp"

namespace lfdem {

namespace {
// LF_DEM's data_ columns (its order and names, LF_DEM 00fa7cc0) and the observable of ours that
// fills each; "" = none (written as "n", LF_DEM's mark of an empty column).
struct DataColumn {
  const char* lfdem;
  const char* ours;
};
const DataColumn kDataColumns[] = {
    {"time", "#time"},
    {"cumulated shear strain", "strain"},
    {"shear rate", "shear_rate"},
    {"viscosity", "viscosity"},
    {"Viscosity(contact)", "viscosity_contact"},
    {"Viscosity(dashpot)", "viscosity_dashpot"},
    {"Viscosity(hydro)", "viscosity_hydro"},
    {"Viscosity(repulsion)", "viscosity_repulsive"},
    {"inviscid function 0th", ""},
    {"inviscid function 3rd", ""},
    {"N1 viscosity", "N1"},
    {"N2 viscosity", "N2"},
    {"particle pressure", "pressure"},
    {"particle pressure contact", "pressure_contact"},
    {"energy", "energy"},
    {"min gap", "min_gap"},
    {"max tangential displacement", "max_tangential_displacement"},
    {"max rolling displacement", ""},
    {"contact number", "contact_number"},
    {"frictional contact number", "frictional_contact_number"},
    {"number of interaction", "n_interactions"},
    {"max velocity", "max_velocity"},
    {"max angular velocity", "max_angular_velocity"},
    {"dt", "dt"},
    {"kn", "#kn"},
    {"kt", "#kt"},
    {"kr", "#kr"},
};
}  // namespace

void write_lfdem_data(std::ostream& o, const TrajectoryReader& r) {
  SimParams p;
  bool have_scene = true;
  try {
    p = parse_scene(r.scene_toml(), r.path() + " (/parameters@scene_toml)", "", false);
  } catch (const InputError&) {
    have_scene = false;
  }
  if (r.n_frames() == 0 && r.n_observable_rows() == 0)
    throw InputError(r.path() + ": the trajectory holds no observable row");
  HostFrame f;
  double phi = 0;
  if (r.n_frames() > 0) {
    r.read_frame(0, f);
    phi = packing_fraction(frame_to_config(f));
  }
  // LF_DEM writes kn, kt, kr in its internal force unit: F_R under stress control, F_H =
  // (gammadot/gammadot0) F_R under rate control
  const double fu = have_scene && p.control == Control::Rate ? p.control_value : 1.0;
  auto old = o.precision(6);
  o << "# LF_DEM version " << r.program_version() << " (lfdem-kokkos conversion of " << r.path() << ")\n";
  o << "# np " << r.n() << "\n# VF " << phi << "\n# Lx " << f.lx << "\n# Ly " << f.ly << "\n# Lz "
    << f.lz << "\n# flow_type shear\n";
  o << "# data in repulsion units.\n";
  int c = 1;
  for (const auto& d : kDataColumns) o << "#" << c++ << ": " << d.lfdem << "\n";
  o << "#" << c << "-" << c + 2 << ": shear strain\n\n";
  const int rows = r.n_observable_rows();
  const TrajectoryReader::Series* time_src = r.has_observable("strain") ? &r.observable("strain") : nullptr;
  for (int k = 0; k < rows; ++k) {
    double strain = 0;
    for (const auto& d : kDataColumns) {
      const std::string ours = d.ours;
      if (ours.empty()) {
        o << "n ";
      } else if (ours == "#time") {
        o << (time_src ? time_src->time[k] : 0.0) << ' ';
      } else if (ours == "#kn" || ours == "#kt" || ours == "#kr") {
        if (!have_scene) {
          o << "n ";
          continue;
        }
        const double v = ours == "#kn" ? p.kn : ours == "#kt" ? p.kt : p.kr;
        o << v / fu << ' ';
      } else if (!r.has_observable(ours)) {
        o << "n ";  // a trajectory written before this observable existed
      } else {
        const double v = r.observable(ours).value[k];
        if (ours == "strain") strain = v;
        o << v << ' ';
      }
    }
    o << strain << " 0 0 \n";
  }
  o.precision(old);
}

}  // namespace lfdem
