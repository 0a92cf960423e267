#pragma once
// Conversions between our HDF5 trajectories and LF_DEM's text formats (configuration .dat,
// par_ and int_ files), and from an LF_DEM parameter file + its command-line control to a
// scene. `lfdem convert` (convert_main) drives them.
#include <iosfwd>
#include <string>
#include <vector>

#include "src/core/frame.hpp"
#include "src/initial_config.hpp"
#include "src/params.hpp"

namespace lfdem {

// ---- configurations
InitialConfig frame_to_config(const HostFrame& f);
HostFrame config_to_frame(const InitialConfig& c);  // zero velocities, no contacts
bool is_hdf5_file(const std::string& path);
// Our HDF5 trajectory (its last frame) or an LF_DEM configuration .dat.
InitialConfig load_initial_config(const std::string& path);
// Area (2D) or volume (3D) fraction of a configuration.
double packing_fraction(const InitialConfig& c);
// dimension, N, phi, size_ratio, large_share of p from the configuration (`source` names the
// file in messages).
void params_from_config(SimParams& p, const InitialConfig& c, const std::string& source);

// ---- LF_DEM par_ / int_ text (docs/physics.md §11; LF_DEM's output with origin_zero_flow = true)
// Each frame starts with LF_DEM's keyworded header: "# cumulated strain : S", "# shear disp :
// D", "# shear rate : R", "# target stress : T" (only when target_stress > 0, i.e. stress
// control) and "# time : t" (ours; LF_DEM's headers hold no time, LF_DEM readers skip the key).
// par_: file header (np, VF, Lx, Ly, Lz, "#N: column" lines), then per frame one line per
// particle: index radius x y z vx vy vz wx wy wz in the centred frame (positions in
// [-L/2, L/2), velocities of particles moved below the mid plane shifted by -gammadot lz).
void write_par_header(std::ostream& o, const HostFrame& f, const std::string& version);
void write_par_frame(std::ostream& o, const HostFrame& f, double target_stress);
// int_: file header, then per frame the frame header and one line per contact (state >= 1):
// p0 p1 state nx ny nz gap fn_lub ft_lub(3) fn_contact ft_contact(3) f_repulsive visc_xF.
// Our trajectories do not store the lubrication and repulsive pair forces nor the per-pair
// viscosity: those columns (8-11, 16, 17) are written as 0 (the header says so).
void write_int_header(std::ostream& o, const HostFrame& f, const std::string& version);
void write_int_frame(std::ostream& o, const HostFrame& f, double target_stress);
// Read LF_DEM par_ (and optionally int_) files back into frames in our conventions (box frame,
// lab velocities, contacts with state >= 1, images from the minimum image convention).
// Reads the files LF_DEM writes: frame headers keyworded ("# cumulated strain : ...", LF_DEM
// since 2017) or one numeric line "# strain shear_disp shear_rate [stress [time]]" (older
// LF_DEM and our earlier writer); the columns are located by the header's "#N: name"
// descriptions (LF_DEM adds columns, e.g. non-affine displacement and angle, and leaves the
// lubrication ones out without lubrication; before 2016 it described each vector component on
// its own line, "#3: position x", and named the index "number of the particle"), LF_DEM's
// fixed 11 / 17 column layouts when the header has none. int_ frames match par_ frames by strain (LF_DEM skips an int_ frame without
// interactions); int_ lines with state 0 (lubrication only) are not contacts. The contact
// normal force is int_'s column "norm of the normal part of the contact force" (LF_DEM: the
// spring only; ours: spring + dashpot). Times: the header's, else integrated from strain and
// shear rate. eta_r = target stress / shear rate under stress control, else 0. `notes` (may be
// null) receives remarks for the user (units other than repulsion units).
std::vector<HostFrame> read_lfdem_par(const std::string& par_path, const std::string& int_path,
                                      std::vector<std::string>* notes = nullptr);

// ---- LF_DEM data_ file from our trajectory (src/convert_data.cpp): LF_DEM's header and its
// data_ columns in its order and names (LF_DEM 00fa7cc0), one row per observable row. Mapping:
// time, cumulated shear strain, shear rate, viscosity, Viscosity(contact) = viscosity_contact
// (ours includes the dashpots), Viscosity(hydro), Viscosity(repulsion), N1 / N2 viscosity,
// particle pressure (contact), energy, min gap, max tangential displacement, contact number,
// frictional contact number, number of interaction, max velocity, max angular velocity, dt, kn,
// kt, kr (LF_DEM's internal force unit: F_R under stress control, F_H = X F_R under rate
// control, as LF_DEM writes them) and shear strain (strain, 0, 0). Viscosity(dashpot), the
// inviscid functions and max rolling displacement are not computed: "n" (LF_DEM's mark
// of an empty column), as is any observable an older trajectory lacks. See docs/interfaces.md
// for how our stress groups differ from LF_DEM's.
class TrajectoryReader;
void write_lfdem_data(std::ostream& o, const TrajectoryReader& r);

// ---- LF_DEM parameter file -> scene
struct LfdemParamConversion {
  SimParams params;
  std::vector<std::string> notes;        // how keys were converted
  std::vector<std::string> ignored;      // output-only LF_DEM keys, no effect on the physics
  std::vector<std::string> unsupported;  // keys (or values) this program cannot reproduce
};
// `control`: LF_DEM's command-line control, "-s 100r" / "-r 0.2r" (also "s:100r", "r:0.2r").
// `config_path` (optional): the LF_DEM configuration the run starts from (sets N, phi, ...).
// lfdem_compat is on in the result. Throws InputError for a malformed file or control.
LfdemParamConversion convert_lfdem_parameters(const std::string& param_path,
                                              const std::string& control,
                                              const std::string& config_path);

// `lfdem convert ...` (argv[0] = "convert"). Returns the exit status.
int convert_main(int argc, char** argv);
std::string convert_help();

}  // namespace lfdem
