// LF_DEM-style data_ file from one of our trajectories (see convert.hpp).
#include <cmath>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "src/convert.hpp"
#include "src/core/errors.hpp"
#include "src/io/h5md.hpp"
#include "src/io/observables.hpp"
#include "src/scene.hpp"

namespace lfdem {

namespace {
// LF_DEM's data_ columns in its order (LF_DEM 00fa7cc0). Each is filled by the observable whose
// registry entry names it (src/observables.cpp, ObservableDef::lfdem), the time, or kn/kt/kr
// from the scene; a column no observable fills is written as "n" (LF_DEM's empty mark).
const char* const kDataColumns[] = {
    "time", "cumulated shear strain", "shear rate", "viscosity", "Viscosity(contact)", "Viscosity(dashpot)",
    "Viscosity(hydro)", "Viscosity(repulsion)", "inviscid function 0th", "inviscid function 3rd", "N1 viscosity",
    "N2 viscosity", "particle pressure", "particle pressure contact", "energy", "min gap",
    "max tangential displacement", "max rolling displacement", "contact number", "frictional contact number",
    "number of interaction", "max velocity", "max angular velocity", "dt", "kn", "kt", "kr",
};
// what fills an LF_DEM column: "#time", "#kn", "#kt", "#kr", an observable name, or ""
std::string column_source(const std::string& lf) {
  if (lf == "time") return "#time";
  if (lf == "kn" || lf == "kt" || lf == "kr") return "#" + lf;
  for (const auto& d : observable_registry())
    if (d.output && d.lfdem == lf) return d.name;
  return "";
}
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
  for (const char* d : kDataColumns) o << "#" << c++ << ": " << d << "\n";
  o << "#" << c << "-" << c + 2 << ": shear strain\n\n";
  const int rows = r.n_observable_rows();
  const TrajectoryReader::Series* time_src = r.has_observable("strain") ? &r.observable("strain") : nullptr;
  for (int k = 0; k < rows; ++k) {
    double strain = 0;
    for (const char* d : kDataColumns) {
      const std::string ours = column_source(d);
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
