#pragma once
// Scenes: the TOML description of a run -> validated lfdem::SimParams (docs/physics.md §1, §11).
//
// Sections and keys (every key optional, defaults = the seed's 2D system = SimParams{}):
//   [system]        dimension, N, size_ratio, large_share, phi, seed, init_file
//   [control]       mode ("stress" | "rate"), value (sigma/sigma0 or gammadot/gammadot0)
//   [hydrodynamics] lubrication ("none" | "normal" | "tangential"), delta, max_gap, sd_coeff
//   [contacts]      friction ("none" | "coulomb" | "infinite"), mu, mu_dynamic, kn, kt, kr,
//                   mu_rolling, relaxation_time, relaxation_time_tan
//   [repulsion]     amplitude, length
//   [conventions]   lfdem_compat, repulsion_prefactor_lfdem, ym_in_su, approx_dashpot_torque,
//                   einstein_term
//   [integration]   method ("euler" | "predictor_corrector"), disp_max, dt_min, dt_max,
//                   max_overlap_abort
//   [solver]        cg_tol, cg_max_iter
//   [run]           strain, sample_from, backend ("default" | "serial")
//   [output]        data_every, frame_every, checkpoint_every
// Every problem (syntax, unknown section or key, wrong type, value out of range) is an
// lfdem::InputError whose message starts with "FILE:LINE:COL:" and names the key.
#include <string>
#include <vector>

#include "src/params.hpp"

namespace lfdem {

// Parse scene text. `source` names it in messages (a path, or "<embedded default scene>").
// `base_dir` resolves a relative [system].init_file ("" = current directory); the resolved
// path is made absolute. `check_files` = false skips the check that init_file can be opened
// (a restart does not read it: the checkpoint holds the configuration).
//
// `overrides` ("section.key=value", as `--set` takes them) are applied after the text, in
// order, validated exactly like keys of the file; their errors start with
// "--set section.key=value: ". A value is read as a TOML value (number, true/false, quoted
// string); a bare word (`--set control.mode=rate`) is a string.
SimParams parse_scene(const std::string& text, const std::string& source,
                      const std::string& base_dir = "", bool check_files = true,
                      const std::vector<std::string>& overrides = {});
// Read and parse a scene file (InputError if it cannot be read), then the overrides.
SimParams load_scene_file(const std::string& path, const std::vector<std::string>& overrides = {});

// One "section.key=value" override, checked against the key table (section and key known).
struct SceneOverride {
  std::string text, section, key, value;
};
SceneOverride parse_override(const std::string& text);

// The resolved scene: every key with its value, as TOML that parse_scene() reads back to the
// identical SimParams (doubles printed with round-trip precision).
std::string scene_to_toml(const SimParams& p);

// The embedded default scene (the seed's system); identical to scenes/monolayer-2d.toml.
const std::string& default_scene_toml();

// Cross-key checks that do not belong to one key (also run by parse_scene). `source` prefixes
// the messages.
// with_configuration: the configuration is given to the engine directly (not generated from
// [system] and not read from [system].init_file), so the generator's packing limit does not apply.
void validate_params(const SimParams& p, const std::string& source, bool with_configuration = false);

// One line per key: "[section].key  (type)  description", for `lfdem scene --keys`.
std::string scene_key_reference();

// Names for enums, as written in scenes.
const char* control_name(Control c);
const char* lubrication_name(LubModel m);
const char* friction_name(FrictionModel m);
const char* integrator_name(Integrator i);

// Shortest decimal text that reads back to exactly x, always with a '.' or an exponent.
std::string format_real(double x);

}  // namespace lfdem
