#pragma once
// Initial configurations: the deterministic bidisperse generator and LF_DEM's text format.
#include <cstdint>
#include <string>
#include <vector>

namespace lfdem {

struct InitialConfig {
  int dim = 2;
  double lx = 0, ly = 0, lz = 0;   // ly = 0 in 2D
  double shear_disp = 0;           // Lees-Edwards offset D_x
  double strain = 0;
  std::vector<double> pos;         // 3N, box frame [0, L)
  std::vector<double> radius;      // N
  std::vector<int> species;        // N (0 small, 1 large)
  int n() const { return (int)radius.size(); }
};

// The densest phi the generator accepts: 0.84 in 2D, 0.64 in 3D (random close packing).
inline double generator_phi_max(int dim) { return dim == 2 ? 0.84 : 0.64; }

// Bidisperse packing at fraction phi (area in 2D, volume in 3D), small radius 1, large radius
// size_ratio, large_share of phi in large particles. Deterministic in the seed, independent of
// the thread count, no overlaps (or overlaps bounded as documented). Throws InputError for an
// impossible phi.
InitialConfig generate_bidisperse(int dim, int N, double size_ratio, double large_share,
                                  double phi, std::uint64_t seed);

// Spatial order used inside the Simulation: by slab of z (gradient), then of y (3D), then by
// x (flow); slabs of the given width (the Simulation uses 2 a_max). Slabs normal to the
// gradient keep their members under shear, so the order stays local without re-sorting.
// Deterministic (ties by index). Returns perm: new index -> index in c.
std::vector<int> spatial_order(const InitialConfig& c, double width);
// The generator's index order: within each species block (species 0 first), by cell rows of
// about cell_width (z, then y, then x). Re-indexes c.pos only (radii and species keep their
// places). generate_bidisperse applies it with cell_width = 2 a_max + 0.6.
void order_within_species(InitialConfig& c, double cell_width);
// c with its particles in the order perm (new index -> index in c)
InitialConfig reordered(const InitialConfig& c, const std::vector<int>& perm);

// InputError "<source>: ..." unless c is a configuration a Simulation can start from:
// dim 2 or 3, N >= 1 with 3N positions, N radii and N species (0 or 1), finite box lengths
// > 0 (ly = 0 in 2D), a finite shear offset, finite radii > 0, finite positions within a few
// box lengths of the cell (they wrap into it), a finite strain >= 0.
void validate_config(const InitialConfig& c, const std::string& source);

// LF_DEM configuration text format (header with np1 np2 vf lx ly lz dispx dispy / disp).
InitialConfig read_lfdem_config(const std::string& path);
void write_lfdem_config(const std::string& path, const InitialConfig& c);

}  // namespace lfdem
