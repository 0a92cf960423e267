// Initial configurations: the deterministic bidisperse generator and LF_DEM's text
// configuration format.
//
// Generator: N_l = round(N (s/r^d) / (s/r^d + 1 - s)) large particles (radius r = size_ratio),
// N_s = N - N_l small (radius 1), s = large_share, d = dim; small ones first (as LF_DEM's files).
// Box side from phi exactly: 2D lx = lz = sqrt(pi sum a^2 / phi), 3D lx = ly = lz =
// cbrt(4pi/3 sum a^3 / phi). Positions: uniform random from a counter-based splitmix64 hash of
// (seed, particle, component), then overlap removal by FIRE minimisation of a harmonic soft
// potential of radii inflated by (1 + eps), over a Verlet list from a cell list (all images when
// the box is smaller than 3 cells). It stops as soon as no pair overlaps with the TRUE radii
// (every gap >= 0), so the result has no overlap at all. Single-threaded host code with a fixed
// summation order: the configuration depends on the seed only (not on threads or backend).
// Iteration cap -> InputError naming the overlap reached.
#include "src/initial_config.hpp"

#include "src/core/le_box.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include "src/core/errors.hpp"

namespace lfdem {

namespace {

constexpr double kPi = 3.14159265358979323846;

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
// Uniform in [0, 1) from (seed, particle, component): counter based.
double uniform01(std::uint64_t seed, std::uint64_t i, std::uint64_t c) {
  std::uint64_t h = splitmix64(seed ^ splitmix64(i * 4 + c + 0x632BE59BD9B4E019ull));
  return (double)(h >> 11) * (1.0 / 9007199254740992.0);
}

struct GenPair {
  int i, j;
  double sx, sy, sz;  // image shift added to r_j
};

// Verlet list of every pair (i < j, or i == j through a non-zero image) with some image closer
// than cutoff(i,j) = (a_i + a_j)(1+eps) + skin.
void build_gen_pairs(int dim, const std::vector<double>& pos, const std::vector<double>& rad,
                     double L[3], double eps, double skin, double amax, std::vector<GenPair>& out) {
  out.clear();
  out.reserve(8 * rad.size());
  const int n = (int)rad.size();
  const double cell_min = 2.0 * amax * (1.0 + eps) + skin;
  int nc[3] = {1, 1, 1};
  bool binned = true;
  for (int d = 0; d < 3; ++d) {
    if (dim == 2 && d == 1) continue;
    const double q = std::floor(L[d] / cell_min);  // may be huge in a dilute box: clamp first
    nc[d] = !(q >= 0) ? 0 : q > 2048 ? 2048 : (int)q;
    if (nc[d] < 3) binned = false;
  }
  // Bound the total cell count (a dilute 3D box would ask for 2048^3): wider cells are as
  // correct, only the candidate lists get longer. Scenes below the bound are unaffected.
  if (binned) {
    const long long limit = std::max<long long>(1LL << 22, 8LL * n);
    long long total = (long long)nc[0] * nc[1] * nc[2];
    while (total > limit) {
      for (int d = 0; d < 3; ++d)
        if (nc[d] > 3) nc[d] = std::max(3, nc[d] / 2);
      total = (long long)nc[0] * nc[1] * nc[2];
    }
  }
  auto cut2 = [&](int i, int j) {
    const double c = (rad[i] + rad[j]) * (1.0 + eps) + skin;
    return c * c;
  };
  if (!binned) {
    // small box: all pairs, all images within one box length
    const int ny = dim == 3 ? 1 : 0;
    for (int i = 0; i < n; ++i)
      for (int j = i; j < n; ++j)
        for (int ix = -1; ix <= 1; ++ix)
          for (int iy = -ny; iy <= ny; ++iy)
            for (int iz = -1; iz <= 1; ++iz) {
              if (i == j && (ix > 0 || (ix == 0 && (iy > 0 || (iy == 0 && iz >= 0))))) continue;
              const double sx = ix * L[0], sy = iy * L[1], sz = iz * L[2];
              const double dx = pos[3 * j] + sx - pos[3 * i];
              const double dy = pos[3 * j + 1] + sy - pos[3 * i + 1];
              const double dz = pos[3 * j + 2] + sz - pos[3 * i + 2];
              if (dx * dx + dy * dy + dz * dz < cut2(i, j)) out.push_back({i, j, sx, sy, sz});
            }
    return;
  }
  const double w[3] = {L[0] / nc[0], dim == 3 ? L[1] / nc[1] : 1.0, L[2] / nc[2]};
  const int ncell = nc[0] * nc[1] * nc[2];
  std::vector<int> cell(n), start(ncell + 1, 0), parts(n);
  auto cidx = [&](double q, int d) {
    int c = (int)std::floor(q / w[d]);
    if (c < 0) c = 0;
    if (c >= nc[d]) c = nc[d] - 1;
    return c;
  };
  for (int i = 0; i < n; ++i) {
    const int c = (cidx(pos[3 * i + 2], 2) * nc[1] + (dim == 3 ? cidx(pos[3 * i + 1], 1) : 0)) * nc[0] +
                  cidx(pos[3 * i], 0);
    cell[i] = c;
    ++start[c + 1];
  }
  for (int c = 0; c < ncell; ++c) start[c + 1] += start[c];
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int i = 0; i < n; ++i) parts[fill[cell[i]]++] = i;  // ascending i within a cell
  }
  const int dyr = dim == 3 ? 1 : 0;
  for (int i = 0; i < n; ++i) {
    const int c = cell[i];
    const int cx = c % nc[0], cy = (c / nc[0]) % nc[1], cz = c / (nc[0] * nc[1]);
    for (int oz = -1; oz <= 1; ++oz)
      for (int oy = -dyr; oy <= dyr; ++oy)
        for (int ox = -1; ox <= 1; ++ox) {
          const int x2 = (cx + ox + nc[0]) % nc[0], y2 = (cy + oy + nc[1]) % nc[1],
                    z2 = (cz + oz + nc[2]) % nc[2];
          const int c2 = (z2 * nc[1] + y2) * nc[0] + x2;
          for (int s = start[c2]; s < start[c2 + 1]; ++s) {
            const int j = parts[s];
            if (j <= i) continue;
            double dx = pos[3 * j] - pos[3 * i], dy = pos[3 * j + 1] - pos[3 * i + 1],
                   dz = pos[3 * j + 2] - pos[3 * i + 2];
            double sx = 0, sy = 0, sz = 0;
            if (dx > 0.5 * L[0]) sx = -L[0]; else if (dx < -0.5 * L[0]) sx = L[0];
            if (dim == 3) { if (dy > 0.5 * L[1]) sy = -L[1]; else if (dy < -0.5 * L[1]) sy = L[1]; }
            if (dz > 0.5 * L[2]) sz = -L[2]; else if (dz < -0.5 * L[2]) sz = L[2];
            dx += sx; dy += sy; dz += sz;
            if (dx * dx + dy * dy + dz * dz < cut2(i, j)) out.push_back({i, j, sx, sy, sz});
          }
        }
  }
}

void wrap_periodic(int dim, std::vector<double>& pos, const double L[3]) {
  const int n = (int)pos.size() / 3;
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) {
      if (dim == 2 && d == 1) { pos[3 * i + 1] = 0; continue; }
      double& q = pos[3 * i + d];
      q -= std::floor(q / L[d]) * L[d];
      if (q >= L[d] || q < 0) q = 0;
    }
}

std::string fmt(double v) {
  std::ostringstream s;
  s << std::setprecision(6) << v;
  return s.str();
}

}  // namespace

// Particles re-indexed by cell rows (z, then y, then x; cells of about cell_width, at most
// 4096 per side) within each species block, species 0 first (src/initial_config.hpp).
void order_within_species(InitialConfig& c, double cell_width) {
  const int N = c.n();
  const double Lv[3] = {c.lx, c.dim == 3 ? c.ly : 0.0, c.lz};
  const double cw = cell_width;
  int nc[3];
  for (int d = 0; d < 3; ++d) nc[d] = Lv[d] > 0 ? std::max(1, std::min(4096, (int)(Lv[d] / cw))) : 1;
  std::vector<long long> key(N);
  for (int i = 0; i < N; ++i) {
    long long k = 0;
    for (int d : {2, 1, 0}) {
      int q = (int)(c.pos[3 * i + d] / Lv[d] * nc[d]);
      if (Lv[d] <= 0) q = 0;
      q = std::max(0, std::min(nc[d] - 1, q));
      k = k * nc[d] + q;
    }
    key[i] = (long long)c.species[i] * (1LL << 40) + k;
  }
  std::vector<int> order(N);
  for (int i = 0; i < N; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key[a] < key[b]; });
  std::vector<double> p2(3 * N);
  for (int k = 0; k < N; ++k)
    for (int d = 0; d < 3; ++d) p2[3 * k + d] = c.pos[3 * order[k] + d];
  c.pos.swap(p2);  // radii/species unchanged: the species blocks keep their places
}

InitialConfig generate_bidisperse(int dim, int N, double size_ratio, double large_share,
                                  double phi, std::uint64_t seed) {
  const std::string where = "generate_bidisperse: ";
  if (dim != 2 && dim != 3) throw InputError(where + "dim must be 2 or 3, got " + std::to_string(dim));
  if (N < 2) throw InputError(where + "N must be >= 2, got " + std::to_string(N));
  if (!(size_ratio >= 1.0) || !std::isfinite(size_ratio))
    throw InputError(where + "size_ratio (a_large/a_small) must be >= 1, got " + fmt(size_ratio));
  if (!(large_share >= 0.0 && large_share <= 1.0))
    throw InputError(where + "large_share must be in [0, 1], got " + fmt(large_share));
  const double phi_max = generator_phi_max(dim);
  if (!(phi > 0.0) || !std::isfinite(phi))
    throw InputError(where + "phi must be > 0, got " + fmt(phi));
  if (phi > phi_max)
    throw InputError(where + "phi = " + fmt(phi) + " is above what a random " + std::to_string(dim) +
                     "D bidisperse packing can reach without overlaps (max " + fmt(phi_max) + ")");

  const double rd = dim == 2 ? size_ratio * size_ratio : size_ratio * size_ratio * size_ratio;
  const double wl = large_share / rd, ws = 1.0 - large_share;
  long long nl = (wl + ws) > 0 ? std::llround((double)N * wl / (wl + ws)) : 0;
  if (nl < 0) nl = 0;
  if (nl > N) nl = N;
  const int NL = (int)nl, NS = N - NL;

  InitialConfig c;
  c.dim = dim;
  c.radius.resize(N);
  c.species.resize(N);
  for (int i = 0; i < N; ++i) {
    const bool large = i >= NS;
    c.radius[i] = large ? size_ratio : 1.0;
    c.species[i] = large ? 1 : 0;
  }
  double sum = 0;  // sum a^2 (2D) or a^3 (3D)
  for (int i = 0; i < N; ++i) sum += dim == 2 ? c.radius[i] * c.radius[i] : std::pow(c.radius[i], 3);
  double L;
  if (dim == 2) {
    L = std::sqrt(kPi * sum / phi);
    c.lx = c.lz = L;
    c.ly = 0;
  } else {
    L = std::cbrt(4.0 * kPi / 3.0 * sum / phi);
    c.lx = c.ly = c.lz = L;
  }
  double Lv[3] = {c.lx, dim == 3 ? c.ly : 0.0, c.lz};
  const double amax = size_ratio;
  if (2.0 * amax > L)
    throw InputError(where + "box side " + fmt(L) + " is smaller than a particle diameter (N = " +
                     std::to_string(N) + " too small for phi = " + fmt(phi) + ")");

  // random placement
  c.pos.assign(3 * N, 0.0);
  for (int i = 0; i < N; ++i) {
    c.pos[3 * i] = uniform01(seed, i, 0) * c.lx;
    c.pos[3 * i + 1] = dim == 3 ? uniform01(seed, i, 1) * c.ly : 0.0;
    c.pos[3 * i + 2] = uniform01(seed, i, 2) * c.lz;
  }

  // Spatial order within each species (small block first): particle i's neighbours are then
  // near i in memory, for the minimiser here and for the simulation's kernels later.
  order_within_species(c, 2.0 * amax + 0.6);

  // FIRE on E = sum 1/2 (sigma - d)^2, sigma = (a_i + a_j)(1 + eps)
  const double phi_soft = dim == 2 ? 0.80 : 0.58;
  double eps = 0.01;
  const double ratio = std::pow(phi_soft / phi, 1.0 / dim) - 1.0;
  if (ratio < eps) eps = std::max(2e-4, ratio);
  const double skin = 0.6;
  const int max_iter = 100000;
  const double dt_max = 0.5, finc = 1.1, fdec = 0.5, alpha0 = 0.1, falpha = 0.99;
  const int nmin = 5;
  double dt = 0.1, alpha = alpha0;
  int since_neg = 0;
  std::vector<double> v(3 * N, 0.0), f(3 * N, 0.0), ref = c.pos;
  std::vector<GenPair> pairs;
  build_gen_pairs(dim, c.pos, c.radius, Lv, eps, skin, amax, pairs);
  double max_ov = 0;
  int it = 0, nbuild = 1;
  for (; it < max_iter; ++it) {
    // forces and the true maximum overlap
    std::fill(f.begin(), f.end(), 0.0);
    max_ov = 0;
    for (const GenPair& q : pairs) {
      const int i = q.i, j = q.j;
      const double dx = c.pos[3 * j] + q.sx - c.pos[3 * i];
      const double dy = c.pos[3 * j + 1] + q.sy - c.pos[3 * i + 1];
      const double dz = c.pos[3 * j + 2] + q.sz - c.pos[3 * i + 2];
      const double r2 = dx * dx + dy * dy + dz * dz;
      const double a2 = c.radius[i] + c.radius[j];
      const double sig = a2 * (1.0 + eps);
      if (r2 >= sig * sig) continue;
      const double r = std::sqrt(r2);
      const double ov_true = (a2 - r) / (0.5 * a2);  // reduced overlap -xi
      if (ov_true > max_ov) max_ov = ov_true;
      if (r <= 0) continue;
      const double fm = (sig - r) / r;
      f[3 * i] -= fm * dx; f[3 * i + 1] -= fm * dy; f[3 * i + 2] -= fm * dz;
      f[3 * j] += fm * dx; f[3 * j + 1] += fm * dy; f[3 * j + 2] += fm * dz;
    }
    if (max_ov <= 0) break;
    // FIRE
    double P = 0, vn = 0, fn = 0;
    for (int k = 0; k < 3 * N; ++k) {
      P += f[k] * v[k];
      vn += v[k] * v[k];
      fn += f[k] * f[k];
    }
    vn = std::sqrt(vn);
    fn = std::sqrt(fn);
    if (P > 0) {
      const double mix = fn > 0 ? alpha * vn / fn : 0.0;
      for (int k = 0; k < 3 * N; ++k) v[k] = (1.0 - alpha) * v[k] + mix * f[k];
      if (++since_neg > nmin) {
        dt = std::min(dt * finc, dt_max);
        alpha *= falpha;
      }
    } else {
      since_neg = 0;
      dt *= fdec;
      alpha = alpha0;
      std::fill(v.begin(), v.end(), 0.0);
    }
    // semi-implicit Euler step (unit mass)
    double dmax2 = 0;
    for (int i = 0; i < N; ++i) {
      double d2 = 0;
      for (int d = 0; d < 3; ++d) {
        if (dim == 2 && d == 1) continue;
        const int k = 3 * i + d;
        v[k] += dt * f[k];
        c.pos[k] += dt * v[k];
        const double dd = c.pos[k] - ref[k];
        d2 += dd * dd;
      }
      dmax2 = std::max(dmax2, d2);
    }
    if (4.0 * dmax2 > skin * skin) {
      wrap_periodic(dim, c.pos, Lv);
      ref = c.pos;
      build_gen_pairs(dim, c.pos, c.radius, Lv, eps, skin, amax, pairs);
      ++nbuild;
    }
  }
  if (std::getenv("LFDEM_GEN_DEBUG"))
    std::fprintf(stderr, "generate_bidisperse: %d iterations, %d list builds, eps %g, %zu pairs\n", it,
                 nbuild, eps, pairs.size());
  if (max_ov > 0)
    throw InputError(where + "could not remove overlaps at phi = " + fmt(phi) + " (N = " +
                     std::to_string(N) + ", " + std::to_string(dim) + "D) within " +
                     std::to_string(max_iter) + " iterations; max reduced overlap reached " +
                     fmt(max_ov) + ". Lower phi.");
  wrap_periodic(dim, c.pos, Lv);
  return c;
}

void validate_config(const InitialConfig& c, const std::string& source) {
  const std::string pre = source + ": invalid configuration: ";
  if (c.dim != 2 && c.dim != 3) throw InputError(pre + "dimension " + std::to_string(c.dim) + " is not 2 or 3");
  const size_t n = c.radius.size();
  if (n == 0) throw InputError(pre + "no particles");
  if (c.pos.size() != 3 * n)
    throw InputError(pre + std::to_string(c.pos.size()) + " position values for " + std::to_string(n) +
                     " particles (3 per particle expected)");
  if (!c.species.empty() && c.species.size() != n)
    throw InputError(pre + std::to_string(c.species.size()) + " species for " + std::to_string(n) + " particles");
  for (size_t i = 0; i < c.species.size(); ++i)
    if (c.species[i] != 0 && c.species[i] != 1)
      throw InputError(pre + "particle " + std::to_string(i) + " has species " + std::to_string(c.species[i]) +
                       " (0 small or 1 large)");
  const double L[3] = {c.lx, c.ly, c.lz};
  const char* nm[3] = {"lx", "ly", "lz"};
  for (int a = 0; a < 3; ++a) {
    if (a == 1 && c.dim == 2) {
      if (c.ly != 0) throw InputError(pre + "ly = " + fmt(c.ly) + " in 2D (must be 0)");
      continue;
    }
    if (!(L[a] > 0) || !std::isfinite(L[a]))
      throw InputError(pre + "box length " + nm[a] + " = " + fmt(L[a]) + " (must be finite and > 0)");
  }
  if (!std::isfinite(c.shear_disp))
    throw InputError(pre + "shear offset " + fmt(c.shear_disp) + " is not finite");
  if (!std::isfinite(c.strain) || c.strain < 0)
    throw InputError(pre + "strain " + fmt(c.strain) + " (must be finite and >= 0)");
  for (size_t i = 0; i < n; ++i) {
    if (!(c.radius[i] > 0) || !std::isfinite(c.radius[i]))
      throw InputError(pre + "particle " + std::to_string(i) + " has radius " + fmt(c.radius[i]) +
                       " (must be finite and > 0)");
    for (int a = 0; a < 3; ++a) {
      if (a == 1 && c.dim == 2) continue;
      const double q = c.pos[3 * i + a];
      if (!std::isfinite(q) || q < -4 * L[a] || q > 5 * L[a])
        throw InputError(pre + "particle " + std::to_string(i) + " has " + "xyz"[a] + " = " + fmt(q) +
                         (std::isfinite(q) ? " outside the box (" + std::string(nm[a]) + " = " + fmt(L[a]) + ")"
                                           : std::string(" (not finite)")));
    }
  }
}

// ------------------------------------------------------------------------------------------
// LF_DEM text configuration:
//   # np1 np2 vf lx ly lz vf1 vf2 disp        (names; the shift may be "disp" or "dispx dispy")
//   # 147 53 0.45 13.9626 13.9626 13.9626 0.225 0.225 0
//   x y z a                                   (one particle per line; 2D: ly = 0, y = 0;
//                                              extra columns ignored)
namespace {

bool parse_double(const std::string& tok, double& v) {
  if (tok.empty()) return false;
  const char* b = tok.c_str();
  char* e = nullptr;
  errno = 0;
  v = std::strtod(b, &e);
  return e != b && *e == '\0' && errno != ERANGE && std::isfinite(v);
}

std::vector<std::string> split_ws(const std::string& s) {
  std::istringstream is(s);
  std::vector<std::string> t;
  std::string w;
  while (is >> w) t.push_back(w);
  return t;
}

}  // namespace

InitialConfig read_lfdem_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("LF_DEM configuration " + path + ": cannot open file");
  auto err = [&](int line, const std::string& what) {
    return InputError("LF_DEM configuration " + path + ", line " + std::to_string(line) + ": " + what);
  };
  std::string l1, l2;
  auto strip_hash = [](std::string s, bool& ok) {
    size_t p = s.find_first_not_of(" \t");
    ok = p != std::string::npos && s[p] == '#';
    return ok ? s.substr(p + 1) : s;
  };
  bool ok1, ok2;
  if (!std::getline(in, l1)) throw err(1, "empty file");
  auto names = split_ws(strip_hash(l1, ok1));
  if (!ok1) throw err(1, "expected a comment header '# np1 np2 vf lx ly lz vf1 vf2 disp'");
  if (!std::getline(in, l2)) throw err(2, "missing header value line");
  auto vals = split_ws(strip_hash(l2, ok2));
  if (!ok2) throw err(2, "expected a comment line of header values");
  if (names.size() != vals.size())
    throw err(2, std::to_string(vals.size()) + " header values for " + std::to_string(names.size()) +
                     " names on line 1");
  double lx = -1, ly = -1, lz = -1, disp = 0;
  long long np1 = -1, np2 = -1;
  for (size_t k = 0; k < names.size(); ++k) {
    double v;
    if (!parse_double(vals[k], v)) throw err(2, "header value '" + vals[k] + "' (" + names[k] + ") is not a number");
    const std::string& nm = names[k];
    if (nm == "lx") lx = v;
    else if (nm == "ly") ly = v;
    else if (nm == "lz") lz = v;
    else if (nm == "disp" || nm == "dispx") disp = v;
    else if (nm == "np1") np1 = std::llround(v);
    else if (nm == "np2") np2 = std::llround(v);
  }
  if (!(lx > 0) || !(lz > 0) || ly < 0)
    throw err(2, "header must give lx > 0, lz > 0 and ly >= 0 (got lx " + fmt(lx) + ", ly " + fmt(ly) +
                     ", lz " + fmt(lz) + ")");
  InitialConfig c;
  c.dim = ly == 0 ? 2 : 3;
  c.lx = lx;
  c.ly = ly;
  c.lz = lz;
  c.shear_disp = disp;
  std::string line;
  int ln = 2;
  while (std::getline(in, line)) {
    ++ln;
    auto t = split_ws(line);
    if (t.empty() || t[0][0] == '#') continue;
    // x y z a (extra columns, e.g. LF_DEM's magnetic variant, are ignored); 2D also x z a
    double v[4];
    const size_t nc = t.size() >= 4 ? 4 : t.size();
    if (t.size() >= 4 || (c.dim == 2 && t.size() == 3)) {
      for (size_t k = 0; k < nc; ++k)
        if (!parse_double(t[k], v[k])) throw err(ln, "'" + t[k] + "' is not a number");
    } else {
      throw err(ln, "expected 4 columns 'x y z a', got " + std::to_string(t.size()));
    }
    double x, y, z, a;
    if (nc == 4) { x = v[0]; y = v[1]; z = v[2]; a = v[3]; }
    else { x = v[0]; y = 0; z = v[1]; a = v[2]; }
    if (!(a > 0)) throw err(ln, "radius must be > 0, got " + t[nc - 1]);
    if (c.dim == 2) y = 0;
    c.pos.push_back(x);
    c.pos.push_back(y);
    c.pos.push_back(z);
    c.radius.push_back(a);
  }
  const int n = c.n();
  if (n == 0) throw err(ln, "no particles");
  if (np1 >= 0 && np2 >= 0 && np1 + np2 != n)
    throw err(ln, "header says np1 + np2 = " + std::to_string(np1 + np2) + " particles, file has " +
                      std::to_string(n));
  // fold the shift into [0, lx) and positions into the primary cell (LE-aware)
  c.shear_disp = std::fmod(c.shear_disp, lx);
  if (c.shear_disp < 0) c.shear_disp += lx;
  const LEBox box{lx, c.dim == 3 ? ly : 0.0, lz, c.shear_disp, c.dim == 2};
  for (int i = 0; i < n; ++i) {
    double& x = c.pos[3 * i];
    double& y = c.pos[3 * i + 1];
    double& z = c.pos[3 * i + 2];
    if (std::fabs(z) > 4 * lz || std::fabs(x) > 1e6 * lx || std::fabs(y) > 1e6 * (ly > 0 ? ly : 1))
      throw InputError("LF_DEM configuration " + path + ": particle " + std::to_string(i) + " at (" + fmt(x) + ", " + fmt(y) + ", " + fmt(z) +
                               ") is far outside the box (lx " + fmt(lx) + ", lz " + fmt(lz) + ")");
    box.wrap(x, y, z);  // the engine's Lees-Edwards wrap (|z| <= 4 lz: checked above)
  }
  const double amin = *std::min_element(c.radius.begin(), c.radius.end());
  c.species.resize(n);
  for (int i = 0; i < n; ++i) c.species[i] = c.radius[i] > amin * (1.0 + 1e-9) ? 1 : 0;
  return c;
}

void write_lfdem_config(const std::string& path, const InitialConfig& c) {
  std::ofstream out(path);
  if (!out) throw InputError("LF_DEM configuration " + path + ": cannot open for writing");
  const int n = c.n();
  long long np1 = 0, np2 = 0;
  double s1 = 0, s2 = 0;
  for (int i = 0; i < n; ++i) {
    const double a = c.radius[i];
    const double m = c.dim == 2 ? kPi * a * a : 4.0 * kPi / 3.0 * a * a * a;
    const bool large = (int)c.species.size() == n ? c.species[i] == 1 : false;
    if (large) { ++np2; s2 += m; } else { ++np1; s1 += m; }
  }
  const double vol = c.dim == 2 ? c.lx * c.lz : c.lx * c.ly * c.lz;
  out << std::setprecision(17);
  out << "# np1 np2 vf lx ly lz vf1 vf2 disp\n";
  out << "# " << np1 << ' ' << np2 << ' ' << (s1 + s2) / vol << ' ' << c.lx << ' '
      << (c.dim == 2 ? 0.0 : c.ly) << ' ' << c.lz << ' ' << s1 / vol << ' ' << s2 / vol << ' '
      << c.shear_disp << '\n';
  for (int i = 0; i < n; ++i)
    out << c.pos[3 * i] << ' ' << (c.dim == 2 ? 0.0 : c.pos[3 * i + 1]) << ' ' << c.pos[3 * i + 2]
        << ' ' << c.radius[i] << '\n';
  if (!out) throw InputError("LF_DEM configuration " + path + ": write failed");
}

std::vector<int> spatial_order(const InitialConfig& c, double width) {
  const int n = c.n();
  std::vector<int> perm(n);
  std::vector<std::array<double, 3>> key(n);
  auto slab = [&](double v, double L) {
    if (!(L > 0)) return 0;
    const int ns = std::max(1, (int)std::floor(L / width));
    double u = v / L;
    u -= std::floor(u);
    return std::min(ns - 1, (int)(u * ns));
  };
  for (int i = 0; i < n; ++i) {
    perm[i] = i;
    const double x = c.pos[3 * i], y = c.pos[3 * i + 1], z = c.pos[3 * i + 2];
    key[i] = {(double)slab(z, c.lz), c.dim == 3 ? (double)slab(y, c.ly) : 0.0, x - c.lx * std::floor(x / c.lx)};
  }
  std::stable_sort(perm.begin(), perm.end(), [&](int a, int b) { return key[a] < key[b]; });
  return perm;
}

InitialConfig reordered(const InitialConfig& c, const std::vector<int>& perm) {
  InitialConfig o = c;
  const int n = c.n();
  for (int i = 0; i < n; ++i) {
    const int q = perm[i];
    for (int a = 0; a < 3; ++a) o.pos[3 * i + a] = c.pos[3 * q + a];
    o.radius[i] = c.radius[q];
    if ((int)c.species.size() == n) o.species[i] = c.species[q];
  }
  return o;
}

}  // namespace lfdem
