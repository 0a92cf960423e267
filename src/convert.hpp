#pragma once
// Conversions between our HDF5 trajectories and LF_DEM's text formats (configuration .dat,
// par_ and int_ files), and from an LF_DEM parameter file + its command-line control to a
// scene. `lfdem convert` (convert_main) drives them.
#include <iosfwd>
#include <string>
#include <vector>

#include "src/frame.hpp"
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

// ---- LF_DEM par_ / int_ text (spec §11; LF_DEM's output with origin_zero_flow = true)
// par_: header, then per frame "# strain shear_disp shear_rate stress time" and one line per
// particle: index radius x y z vx vy vz wx wy wz in the centred frame (positions in
// [-L/2, L/2), velocities of particles moved below the mid plane shifted by -gammadot lz).
void write_par_header(std::ostream& o, const HostFrame& f, const std::string& version);
void write_par_frame(std::ostream& o, const HostFrame& f);
// int_: header, then per frame the same "#" line and one line per contact (state >= 1):
// p0 p1 state nx ny nz gap fn_lub ft_lub(3) fn_contact ft_contact(3) f_repulsive visc_xF.
// Our trajectories do not store the lubrication and repulsive pair forces nor the per-pair
// viscosity: those columns (8-11, 16, 17) are written as 0 (the header says so).
void write_int_header(std::ostream& o, const HostFrame& f, const std::string& version);
void write_int_frame(std::ostream& o, const HostFrame& f);
// Read LF_DEM par_ (and optionally int_) files back into frames in our conventions (box frame,
// lab velocities, contacts with state >= 1, images from the minimum image convention).
std::vector<HostFrame> read_lfdem_par(const std::string& par_path, const std::string& int_path);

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
