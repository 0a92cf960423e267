// Conversions between our HDF5 trajectories and LF_DEM's text formats; LF_DEM parameter files
// to scenes; `lfdem convert`.
#include "src/convert.hpp"

#include "src/terms.hpp"

#include <hdf5.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <climits>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include "kernels/types.hpp"
#include "src/core/errors.hpp"
#include "src/io/h5md.hpp"
#include "src/scene.hpp"
#include "src/io/xdmf.hpp"

namespace lfdem {
std::string program_version();

// ---------------------------------------------------------------------------------------------
InitialConfig frame_to_config(const HostFrame& f) {
  InitialConfig c;
  c.dim = f.dim;
  c.lx = f.lx;
  c.ly = f.ly;
  c.lz = f.lz;
  c.shear_disp = f.shear_disp;
  c.strain = f.strain;
  c.pos = f.pos;
  c.radius = f.radius;
  c.species = f.species;
  return c;
}

HostFrame config_to_frame(const InitialConfig& c) {
  HostFrame f;
  f.dim = c.dim;
  f.N = c.n();
  f.lx = c.lx;
  f.ly = c.ly;
  f.lz = c.lz;
  f.shear_disp = c.shear_disp;
  f.strain = c.strain;
  f.pos = c.pos;
  f.vel.assign(c.pos.size(), 0.0);
  f.omega.assign(c.pos.size(), 0.0);
  f.radius = c.radius;
  f.species = c.species;
  if (f.species.size() != f.radius.size()) {
    double amin = f.radius.empty() ? 0 : *std::min_element(f.radius.begin(), f.radius.end());
    f.species.resize(f.radius.size());
    for (size_t i = 0; i < f.radius.size(); ++i) f.species[i] = f.radius[i] > amin * (1 + 1e-9);
  }
  f.obs.strain = c.strain;
  return f;
}

bool is_hdf5_file(const std::string& path) {
  h5::quiet_errors();
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return false;
  return H5Fis_hdf5(path.c_str()) > 0;
}

InitialConfig load_initial_config(const std::string& path) {
  if (is_hdf5_file(path)) {
    TrajectoryReader r(path);
    if (r.n_frames() == 0) throw InputError(path + ": the trajectory holds no frame");
    HostFrame f;
    r.read_frame(-1, f);
    InitialConfig c = frame_to_config(f);
    validate_config(c, path + " (last frame)");
    return c;
  }
  std::ifstream test(path);
  if (!test) throw InputError(path + ": cannot open the initial configuration");
  InitialConfig c = read_lfdem_config(path);
  validate_config(c, path);
  return c;
}

double packing_fraction(const InitialConfig& c) {
  double s = 0;
  for (double a : c.radius) s += c.dim == 2 ? M_PI * a * a : 4.0 / 3.0 * M_PI * a * a * a;
  double v = c.dim == 2 ? c.lx * c.lz : c.lx * c.ly * c.lz;
  return v > 0 ? s / v : 0;
}

void params_from_config(SimParams& p, const InitialConfig& c, const std::string& source) {
  if (c.dim != 2 && c.dim != 3)
    throw InputError(source + ": the configuration's dimension " + std::to_string(c.dim) + " is not 2 or 3");
  p.dim = c.dim;
  if (c.n() < 2) throw InputError(source + ": the configuration holds fewer than 2 particles");
  p.N = c.n();
  p.phi = packing_fraction(c);
  if (!(p.phi > 0 && p.phi < 1))
    throw InputError(source + ": the configuration's packing fraction " + format_real(p.phi) +
                     " is not in (0, 1)");
  double amin = *std::min_element(c.radius.begin(), c.radius.end());
  double amax = *std::max_element(c.radius.begin(), c.radius.end());
  p.size_ratio = amin > 0 ? amax / amin : 1.0;
  double vl = 0, vt = 0;
  for (int i = 0; i < c.n(); ++i) {
    double a = c.radius[i];
    double v = c.dim == 2 ? a * a : a * a * a;
    vt += v;
    bool large = (size_t)i < c.species.size() ? c.species[i] == 1 : a > amin * (1 + 1e-9);
    if (large) vl += v;
  }
  p.large_share = vt > 0 ? vl / vt : 0;
}

// ---------------------------------------------------------------------------------------------
namespace {

Box box_of(const HostFrame& f) {
  Box b;
  b.lx = f.lx;
  b.ly = f.ly;
  b.lz = f.lz;
  b.shear_disp = f.shear_disp;
  b.twod = f.dim == 2;
  return b;
}

void text_header(std::ostream& o, const HostFrame& f, const std::string& version) {
  double phi = packing_fraction(frame_to_config(f));
  o << "# LF_DEM version " << version << " (lfdem-kokkos conversion)\n";
  o << "# np " << f.N << "\n";
  o << "# VF " << phi << "\n";
  o << "# Lx " << f.lx << "\n# Ly " << f.ly << "\n# Lz " << f.lz << "\n";
  o << "# flow_type shear\n";
  o << "# data in repulsion units.\n";
}

// LF_DEM's keyworded frame header, plus the simulated time (a key LF_DEM does not write)
void frame_line(std::ostream& o, const HostFrame& f, double target_stress) {
  o << "# cumulated strain : " << f.strain << "\n# shear disp : " << f.shear_disp
    << "\n# shear rate : " << f.shear_rate << "\n";
  if (target_stress > 0) o << "# target stress : " << target_stress << "\n";
  o << "# time : " << f.time << "\n";
}

bool parse_numbers(const std::string& s, std::vector<double>& out) {
  out.clear();
  std::istringstream in(s);
  std::string tok;
  while (in >> tok) {
    char* end = nullptr;
    double v = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0') return false;
    out.push_back(v);
  }
  return true;
}

}  // namespace

void write_par_header(std::ostream& o, const HostFrame& f, const std::string& version) {
  text_header(o, f, version);
  o << "#1: particle index\n#2: radius\n#3-5: position (x, y, z)\n#6-8: velocity (x, y, z)\n"
       "#9-11: angular velocity (x, y, z)\n\n";
}

void write_par_frame(std::ostream& o, const HostFrame& f, double target_stress) {
  auto old = o.precision(10);
  frame_line(o, f, target_stress);
  const double lx = f.lx, ly = f.ly, lz = f.lz;
  for (int i = 0; i < f.N; ++i) {
    double x = f.pos[3 * i] - lx / 2, y = f.dim == 2 ? 0.0 : f.pos[3 * i + 1] - ly / 2,
           z = f.pos[3 * i + 2] - lz / 2;
    double vx = f.vel[3 * i];
    // LF_DEM shiftUpCoordinate: back to z in [0, lz), then images of the upper half go below
    z += lz / 2;
    if (z > lz / 2) {
      x -= f.shear_disp;
      if (x < -lx / 2) x += lx;
      z -= lz;
      vx -= f.shear_rate * lz;
    }
    o << i << ' ' << f.radius[i] << ' ' << x << ' ' << y << ' ' << z << ' ' << vx << ' '
      << f.vel[3 * i + 1] << ' ' << f.vel[3 * i + 2] << ' ' << f.omega[3 * i] << ' '
      << f.omega[3 * i + 1] << ' ' << f.omega[3 * i + 2] << '\n';
  }
  o.precision(old);
}

void write_int_header(std::ostream& o, const HostFrame& f, const std::string& version) {
  text_header(o, f, version);
  o << "#1: particle 1 label\n#2: particle 2 label\n"
       "#3: contact state (0 = no contact, 1 = frictionless contact, 2 = non-sliding "
       "frictional, 3 = sliding frictional)\n"
       "#4-6: normal vector, oriented from particle 1 to particle 2\n"
       "#7: dimensionless gap = s-2, s = 2r/(a1+a2)\n"
       "#8: normal part of the lubrication force\n"
       "#9-11: tangential part of the lubrication force\n"
       "#12: norm of the normal part of the contact force\n"
       "#13-15: tangential part of the contact force\n"
       "#16: norm of the normal repulsive force\n"
       "#17: Viscosity contribution of contact xF\n"
       "# lfdem-kokkos: contacts only (state >= 1); columns 8-11, 16 and 17 are not stored in "
       "our trajectories and are written as 0.\n\n";
}

void write_int_frame(std::ostream& o, const HostFrame& f, double target_stress) {
  auto old = o.precision(10);
  frame_line(o, f, target_stress);
  Box b = box_of(f);
  for (size_t k = 0; k < f.c_p0.size(); ++k) {
    int i = f.c_p0[k], j = f.c_p1[k];
    double dx = f.pos[3 * j] - f.pos[3 * i], dy = f.pos[3 * j + 1] - f.pos[3 * i + 1],
           dz = f.pos[3 * j + 2] - f.pos[3 * i + 2];
    int nx, ny, nz;
    b.min_image(dx, dy, dz, nx, ny, nz);
    double r = std::sqrt(dx * dx + dy * dy + dz * dz);
    double gap = 2 * r / (f.radius[i] + f.radius[j]) - 2;
    if (r > 0) { dx /= r; dy /= r; dz /= r; }
    o << i << ' ' << j << ' ' << f.c_state[k] << ' ' << dx << ' ' << dy << ' ' << dz << ' ' << gap
      << " 0 0 0 0 " << f.c_fn[k] << ' ' << f.c_ft[3 * k] << ' ' << f.c_ft[3 * k + 1] << ' '
      << f.c_ft[3 * k + 2] << " 0 0\n";
  }
  o.precision(old);
}

namespace {

// One LF_DEM par_/int_ text file, parsed without interpretation: the file header (np, box,
// units, the "#N: name" / "#N-M: name" column descriptions) and the frames with their rows.
// Frame headers in either of LF_DEM's two formats:
//   keyworded (LF_DEM since 2017): "# cumulated strain : 0", "# shear disp : 0",
//     "# shear rate : 2.8", "# target stress : 100" (stress control only); other "# key : value"
//     lines (extensional flow) are ignored;
//   one line of numbers (older LF_DEM, and lfdem-kokkos before this reader):
//     "# strain shear_disp shear_rate [stress [time]]".
struct TextColumn {
  std::string name;
  int first = 0, width = 1;  // 0-based first column
};
struct TextFrame {
  double strain = 0, disp = 0, rate = 0, stress = 0, time = 0;
  bool has_stress = false, has_time = false;
  int line = 0;  // line of the frame header
  std::vector<std::vector<double>> rows;
  std::vector<int> row_lines;
};
struct TextFile {
  std::string path;
  int np = -1;
  double lx = -1, ly = -1, lz = -1;
  std::string units;  // "repulsion" in "# data in repulsion units."
  std::vector<TextColumn> cols;
  std::vector<TextFrame> frames;
  // column of `name` (exact, or a prefix when `prefix`); -1 when the header does not list it
  int column(const std::string& name, int width, bool prefix = false) const {
    for (const auto& c : cols)
      if ((prefix ? c.name.rfind(name, 0) == 0 : c.name == name) && c.width == width) return c.first;
    return -1;
  }
  // first of the three columns of a vector: "#3-5: position (x, y, z)" (since 2016) or
  // "#3: position x" / "#13: tangential part of the contact force, x" (LF_DEM before 2016)
  int vector_column(const std::string& base) const {
    for (const auto& c : cols)
      if (c.width == 3 && (c.name == base || c.name.rfind(base + " (", 0) == 0)) return c.first;
    for (const auto& c : cols)
      if (c.width == 1 && (c.name == base + " x" || c.name == base + ", x")) return c.first;
    return -1;
  }
};

std::string trim_ws(const std::string& s) {
  size_t a = s.find_first_not_of(" \t\r\n"), b = s.find_last_not_of(" \t\r\n");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

bool parse_real(const std::string& s, double& x) {
  const std::string t = trim_ws(s);
  char* end = nullptr;
  x = std::strtod(t.c_str(), &end);
  return !t.empty() && end && *end == '\0';
}

TextFile read_lfdem_text(const std::string& path, const char* what) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the " + what + " file");
  TextFile tf;
  tf.path = path;
  std::string line;
  int lineno = 0;
  std::vector<double> v;
  auto at = [&](int l) { return path + ":" + std::to_string(l) + ": "; };
  auto current = [&](const std::string& key) -> TextFrame& {
    if (tf.frames.empty())
      throw InputError(at(lineno) + "'# " + key + " : ...' before the frame's '# cumulated strain : ...' line");
    return tf.frames.back();
  };
  while (std::getline(in, line)) {
    ++lineno;
    const std::string t = trim_ws(line);
    if (t.empty()) continue;
    if (t[0] != '#') {
      if (tf.frames.empty())
        throw InputError(at(lineno) + "data line before the first frame header (expected '# cumulated "
                         "strain : ...' (LF_DEM) or '# strain shear_disp shear_rate ...' before it)");
      if (!parse_numbers(t, v) || v.empty())
        throw InputError(at(lineno) + "expected a line of numbers, got '" + t.substr(0, 60) + "'");
      tf.frames.back().rows.push_back(v);
      tf.frames.back().row_lines.push_back(lineno);
      continue;
    }
    const std::string body = trim_ws(t.substr(1));
    // column description "#3-5: position (x, y, z)"
    {
      size_t k = 0;
      while (k < body.size() && std::isdigit((unsigned char)body[k])) ++k;
      size_t colon = body.find(':');
      if (k > 0 && colon != std::string::npos &&
          (colon == k || (body[k] == '-' && std::all_of(body.begin() + k + 1, body.begin() + colon,
                                                         [](char c) { return std::isdigit((unsigned char)c); })))) {
        const int a = std::atoi(body.substr(0, k).c_str());
        const int b = colon == k ? a : std::atoi(body.substr(k + 1, colon - k - 1).c_str());
        if (a < 1 || b < a) throw InputError(at(lineno) + "bad column description '" + t + "'");
        if (tf.frames.empty()) tf.cols.push_back({trim_ws(body.substr(colon + 1)), a - 1, b - a + 1});
        continue;
      }
    }
    // keyworded frame header "# key : value"
    const size_t sep = body.find(" : ");
    if (sep != std::string::npos) {
      const std::string key = trim_ws(body.substr(0, sep));
      double x;
      if (!parse_real(body.substr(sep + 3), x))
        throw InputError(at(lineno) + "'" + key + "' is not followed by a number");
      if (key == "cumulated strain") {
        TextFrame f;
        f.strain = x;
        f.line = lineno;
        tf.frames.push_back(std::move(f));
      } else if (key == "shear disp") {
        current(key).disp = x;
      } else if (key == "shear rate") {
        current(key).rate = x;
      } else if (key == "target stress") {
        current(key).stress = x;
        current(key).has_stress = true;
      } else if (key == "time") {  // lfdem-kokkos' own par_/int_ files
        current(key).time = x;
        current(key).has_time = true;
      }  // other keys (extensional flow) carry nothing we store
      continue;
    }
    // one-line numeric frame header
    if (parse_numbers(body, v) && v.size() >= 3) {
      TextFrame f;
      f.strain = v[0];
      f.disp = v[1];
      f.rate = v[2];
      if (v.size() >= 4 && v[3] != 0) {  // older LF_DEM writes 0 under rate control
        f.stress = v[3];
        f.has_stress = true;
      }
      if (v.size() >= 5) {
        f.time = v[4];
        f.has_time = true;
      }
      f.line = lineno;
      tf.frames.push_back(std::move(f));
      continue;
    }
    // file header "# np 40", "# Lx 14.67", "# data in repulsion units."
    std::istringstream h(body);
    std::string key;
    h >> key;
    if (key == "np") h >> tf.np;
    else if (key == "Lx") h >> tf.lx;
    else if (key == "Ly") h >> tf.ly;
    else if (key == "Lz") h >> tf.lz;
    else if (key == "data") {
      std::string w1, unit;
      h >> w1 >> unit;  // "in", "repulsion"
      tf.units = unit;
    }
  }
  return tf;
}

// time of each frame: the header's when it has one; otherwise (LF_DEM's keyworded headers hold
// no time) integrated from the strains with the mean shear rate between frames
void fill_times(std::vector<HostFrame>& frames, const std::vector<TextFrame>& tfs) {
  double t = 0;
  for (size_t k = 0; k < frames.size(); ++k) {
    if (tfs[k].has_time) {
      t = tfs[k].time;
    } else if (k == 0) {
      t = tfs[0].rate > 0 ? tfs[0].strain / tfs[0].rate : 0.0;
    } else {
      const double r = 0.5 * (tfs[k].rate + tfs[k - 1].rate);
      if (r > 0) t += (tfs[k].strain - tfs[k - 1].strain) / r;
    }
    frames[k].time = t;
    frames[k].obs.time = t;
  }
}

}  // namespace

std::vector<HostFrame> read_lfdem_par(const std::string& par_path, const std::string& int_path,
                                      std::vector<std::string>* notes) {
  const TextFile P = read_lfdem_text(par_path, "par_");
  if (P.frames.empty()) throw InputError(par_path + ": no frame found (not an LF_DEM par_ file?)");
  if (P.np <= 0 || P.lx <= 0 || P.lz <= 0 || P.ly < 0)
    throw InputError(par_path + ": the header must give '# np N', '# Lx', '# Ly' and '# Lz' "
                     "before the first frame (got np " + std::to_string(P.np) + ")");
  if (notes && !P.units.empty() && P.units != "repulsion" && P.units != "repulsive")
    notes->push_back(par_path + ": data in " + P.units + " units, kept as they are (lfdem-kokkos "
                     "works in repulsion units: rates in gammadot0, forces in F_R)");
  // columns: from the header's descriptions, or LF_DEM's fixed layout when it has none
  int c_idx = 0, c_rad = 1, c_pos = 2, c_vel = 5, c_om = 8;
  if (!P.cols.empty()) {
    c_idx = P.column("particle index", 1);
    if (c_idx < 0) c_idx = P.column("number of the particle", 1);  // LF_DEM before 2016
    c_rad = P.column("radius", 1);
    c_pos = P.vector_column("position");
    c_vel = P.vector_column("velocity");
    c_om = P.vector_column("angular velocity");
    const char* missing = c_idx < 0 ? "particle index" : c_rad < 0 ? "radius" : c_pos < 0 ? "position (x, y, z)"
                          : c_vel < 0 ? "velocity (x, y, z)" : c_om < 0 ? "angular velocity (x, y, z)" : nullptr;
    if (missing)
      throw InputError(par_path + ": the column descriptions of the header list no '" + missing + "' column");
  }
  const int need = std::max({c_idx, c_rad, c_pos + 2, c_vel + 2, c_om + 2}) + 1;
  const int np = P.np;
  const double lx = P.lx, ly = P.ly, lz = P.lz;
  std::vector<HostFrame> frames;
  for (const TextFrame& T : P.frames) {
    HostFrame F;
    F.dim = ly == 0 ? 2 : 3;
    F.N = np;
    F.lx = lx; F.ly = ly; F.lz = lz;
    F.strain = T.strain;
    F.shear_disp = T.disp;
    F.shear_rate = T.rate;
    F.obs.strain = F.strain;
    F.obs.shear_rate = F.shear_rate;
    // eta_r = sigma / gammadot (stress in sigma0 = F_R/a^2 units, rate in gammadot0)
    F.obs.viscosity = T.has_stress && T.rate != 0 ? T.stress / T.rate : 0;
    F.step = (long)frames.size();
    F.obs.step = F.step;
    F.pos.assign(3 * np, 0); F.vel.assign(3 * np, 0); F.omega.assign(3 * np, 0);
    F.radius.assign(np, 0); F.species.assign(np, 0);
    if ((int)T.rows.size() != np)
      throw InputError(par_path + ":" + std::to_string(T.line) + ": the frame at strain " +
                       format_real(T.strain) + " has " + std::to_string(T.rows.size()) +
                       " particle lines, the header says np " + std::to_string(np));
    std::vector<char> seen(np, 0);
    for (size_t r = 0; r < T.rows.size(); ++r) {
      const auto& v = T.rows[r];
      const std::string at = par_path + ":" + std::to_string(T.row_lines[r]) + ": ";
      if ((int)v.size() < need)
        throw InputError(at + std::to_string(v.size()) + " columns, the header's layout needs " +
                         std::to_string(need));
      const int i = (int)v[c_idx];
      if (i < 0 || i >= np || (double)i != v[c_idx])
        throw InputError(at + "particle index " + format_real(v[c_idx]) + " out of range [0, " +
                         std::to_string(np) + ")");
      if (seen[i]) throw InputError(at + "particle " + std::to_string(i) + " appears twice in the frame");
      seen[i] = 1;
      // back from LF_DEM's centred frame (origin_zero_flow): particles shifted below the mid
      // plane return above it, with the Lees-Edwards offset and the velocity jump
      double x = v[c_pos], y = v[c_pos + 1], z = v[c_pos + 2], vx = v[c_vel];
      if (z < 0) {
        z += lz;
        x += F.shear_disp;
        vx += F.shear_rate * lz;
      }
      x += lx / 2;
      x = std::fmod(x, lx);
      if (x < 0) x += lx;
      if (x >= lx) x = 0;
      y = F.dim == 2 ? 0.0 : y + ly / 2;
      if (z >= lz) z -= lz;
      F.radius[i] = v[c_rad];
      F.pos[3 * i] = x; F.pos[3 * i + 1] = y; F.pos[3 * i + 2] = z;
      F.vel[3 * i] = vx; F.vel[3 * i + 1] = v[c_vel + 1]; F.vel[3 * i + 2] = v[c_vel + 2];
      for (int a = 0; a < 3; ++a) F.omega[3 * i + a] = v[c_om + a];
    }
    const double amin = *std::min_element(F.radius.begin(), F.radius.end());
    for (int i = 0; i < np; ++i) F.species[i] = F.radius[i] > amin * (1 + 1e-9);
    frames.push_back(std::move(F));
  }
  fill_times(frames, P.frames);
  if (int_path.empty()) return frames;

  const TextFile I = read_lfdem_text(int_path, "int_");
  int c_p0 = 0, c_p1 = 1, c_st = 2, c_fn = 11, c_ft = 12;
  if (!I.cols.empty()) {
    c_p0 = I.column("particle 1 label", 1);
    c_p1 = I.column("particle 2 label", 1);
    c_st = I.column("contact state", 1, true);
    c_fn = I.column("norm of the normal part of the contact force", 1);
    c_ft = I.vector_column("tangential part of the contact force");
    const char* missing = c_p0 < 0 ? "particle 1 label" : c_p1 < 0 ? "particle 2 label" : c_st < 0 ? "contact state"
                          : c_fn < 0 ? "norm of the normal part of the contact force"
                          : c_ft < 0 ? "tangential part of the contact force" : nullptr;
    if (missing)
      throw InputError(int_path + ": the column descriptions of the header list no '" + missing + "' column");
  }
  const int ineed = std::max({c_p0, c_p1, c_st, c_fn, c_ft + 2}) + 1;
  if (I.np > 0 && I.np != np)
    throw InputError(int_path + ": np " + std::to_string(I.np) + " differs from " + par_path +
                     "'s np " + std::to_string(np));
  // LF_DEM writes no int_ frame when there is no interaction: frames match by strain
  size_t t = 0;
  for (const TextFrame& T : I.frames) {
    const double tol = 1e-9 * std::max(1.0, std::fabs(T.strain));
    while (t < frames.size() && std::fabs(frames[t].strain - T.strain) > tol) ++t;
    if (t >= frames.size())
      throw InputError(int_path + ":" + std::to_string(T.line) + ": frame at strain " + format_real(T.strain) +
                       " has no par_ frame at that strain in " + par_path);
    HostFrame& F = frames[t];
    const Box b = box_of(F);
    for (size_t r = 0; r < T.rows.size(); ++r) {
      const auto& v = T.rows[r];
      const std::string at = int_path + ":" + std::to_string(T.row_lines[r]) + ": ";
      if ((int)v.size() < ineed)
        throw InputError(at + std::to_string(v.size()) + " columns, the header's layout needs " +
                         std::to_string(ineed));
      const int state = (int)v[c_st];
      if (state < 1) continue;  // a lubrication-only interaction, not a contact
      int i = (int)v[c_p0], j = (int)v[c_p1];
      if (i < 0 || j < 0 || i >= F.N || j >= F.N || i == j)
        throw InputError(at + "particle labels " + std::to_string(i) + ", " + std::to_string(j) +
                         " out of range [0, " + std::to_string(F.N) + ")");
      const double sgn = i > j ? -1.0 : 1.0;  // tangential force on our p0 = min(i, j)
      if (i > j) std::swap(i, j);
      double dx = F.pos[3 * j] - F.pos[3 * i], dy = F.pos[3 * j + 1] - F.pos[3 * i + 1],
             dz = F.pos[3 * j + 2] - F.pos[3 * i + 2];
      int nx, ny, nz;
      b.min_image(dx, dy, dz, nx, ny, nz);
      F.c_p0.push_back(i);
      F.c_p1.push_back(j);
      F.c_state.push_back(state);
      F.c_fn.push_back(v[c_fn]);
      F.c_ft.insert(F.c_ft.end(), {sgn * v[c_ft], sgn * v[c_ft + 1], sgn * v[c_ft + 2]});
      F.c_image.insert(F.c_image.end(), {nx, ny, nz});
    }
    ++t;
  }
  for (auto& F : frames) F.obs.n_contacts = (int)F.c_p0.size();
  return frames;
}

// ---------------------------------------------------------------------------------------------
// LF_DEM parameter files
namespace {

std::string trim(const std::string& s) {
  size_t a = s.find_first_not_of(" \t\r\n"), b = s.find_last_not_of(" \t\r\n");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

struct RawValue {
  std::string text;
  int line = 0;
};

// "5000r" -> (5000, "r"); "0.5kn" -> (0.5, "kn"); "tangential" -> not a number
bool split_number(const std::string& s, double& x, std::string& suffix) {
  const char* c = s.c_str();
  char* end = nullptr;
  x = std::strtod(c, &end);
  if (end == c) return false;
  suffix = trim(std::string(end));
  return true;
}

}  // namespace

LfdemParamConversion convert_lfdem_parameters(const std::string& param_path,
                                              const std::string& control,
                                              const std::string& config_path) {
  LfdemParamConversion r;
  SimParams& p = r.params;
  std::ifstream in(param_path, std::ios::binary);
  if (!in) throw InputError(param_path + ": cannot open the LF_DEM parameter file");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  // strip comments, keeping line numbers
  std::string clean;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text.compare(i, 2, "/*") == 0) {
      size_t e = text.find("*/", i + 2);
      if (e == std::string::npos) {
        int line = 1 + (int)std::count(text.begin(), text.begin() + i, '\n');
        throw InputError(param_path + ":" + std::to_string(line) + ": unterminated /* comment");
      }
      for (size_t k = i; k < e + 2; ++k) clean += text[k] == '\n' ? '\n' : ' ';
      i = e + 1;
    } else if (text.compare(i, 2, "//") == 0) {
      while (i < text.size() && text[i] != '\n') { clean += ' '; ++i; }
      if (i < text.size()) clean += '\n';
    } else {
      clean += text[i];
    }
  }
  std::map<std::string, RawValue> raw;
  std::vector<std::string> order;
  {
    size_t pos = 0;
    int line = 1;
    while (pos < clean.size()) {
      size_t semi = clean.find(';', pos);
      std::string stmt = clean.substr(pos, semi == std::string::npos ? std::string::npos : semi - pos);
      size_t first = stmt.find_first_not_of(" \t\r\n");
      int stmt_line = line + (int)std::count(stmt.begin(),
                                             stmt.begin() + (first == std::string::npos ? 0 : first), '\n');
      line += (int)std::count(stmt.begin(), stmt.end(), '\n');
      std::string t = trim(stmt);
      if (!t.empty()) {
        if (semi == std::string::npos)
          throw InputError(param_path + ":" + std::to_string(stmt_line) + ": missing ';' after '" + t + "'");
        auto eq = t.find('=');
        if (eq == std::string::npos)
          throw InputError(param_path + ":" + std::to_string(stmt_line) +
                           ": expected 'key = value;', got '" + t + "'");
        std::string k = trim(t.substr(0, eq)), v = trim(t.substr(eq + 1));
        if (v.find('=') != std::string::npos || v.find('\n') != std::string::npos ||
            k.find_first_of(" \t\n") != std::string::npos) {
          std::string first = t.substr(0, t.find('\n'));
          throw InputError(param_path + ":" + std::to_string(stmt_line) + ": missing ';' after '" +
                           trim(first) + "' (expected 'key = value;')");
        }
        if (v.size() >= 2 && v.front() == '"' && v.back() == '"') v = v.substr(1, v.size() - 2);
        if (k == "repulsiveforce_length") {
          r.notes.push_back("repulsiveforce_length is the old name of repulsive_length");
          k = "repulsive_length";
        }
        if (!raw.count(k)) order.push_back(k);
        raw[k] = {v, stmt_line};
      }
      if (semi == std::string::npos) break;
      pos = semi + 1;
    }
  }
  auto at = [&](const std::string& k) {
    return param_path + ":" + std::to_string(raw[k].line) + ": " + k + " = " + raw[k].text + ": ";
  };

  // control
  std::string ctl = trim(control);
  char mode = 0;
  std::string cval;
  if (ctl.size() > 2 && ctl[0] == '-' && (ctl[1] == 's' || ctl[1] == 'r')) {
    mode = ctl[1];
    cval = trim(ctl.substr(2));
  } else if (ctl.size() > 2 && (ctl[0] == 's' || ctl[0] == 'r') && ctl[1] == ':') {
    mode = ctl[0];
    cval = trim(ctl.substr(2));
  } else {
    throw InputError("LF_DEM control '" + control + "': expected -s VALUEr (stress) or -r VALUEr (rate)");
  }
  double X;
  std::string xs;
  if (!split_number(cval, X, xs) || !(X > 0))
    throw InputError("LF_DEM control '" + control + "': the value must be a positive number");
  if (xs != "r" && !xs.empty())
    throw InputError("LF_DEM control '" + control + "': only repulsion units ('r') are supported, got '" + xs + "'");
  if (xs.empty()) r.notes.push_back("control without a unit suffix taken in repulsion units (r)");
  const bool rate = mode == 'r';
  p.control = rate ? Control::Rate : Control::Stress;
  p.control_value = X;

  // LF_DEM defaults (docs/physics.md §11), then the file
  p.lubrication = LubModel::Tangential;
  p.lub_delta = 1e-3;
  p.lub_max_gap = 0.5;
  p.sd_coeff = 1.0;
  p.friction = FrictionModel::Coulomb;
  p.mu = 1.0;
  p.mu_dynamic = -1.0;
  p.mu_rolling = 0;
  p.kn = 2000;
  p.kr = 0;
  p.contact_relaxation_time = 1e-3;
  p.contact_relaxation_time_tan = -1;
  set_term_value(p, "repulsion", "amplitude", 1.0);
  set_term_value(p, "repulsion", "length", 0.05);
  p.integrator = Integrator::PredictorCorrector;
  p.disp_max = 1e-3;
  // LF_DEM's adaptTimeStep: the sliding speed of the previous step. To reproduce LF_DEM's run,
  // its bias included (at low stress <Z> a fifth low: perf/bias/README.md); the default scene
  // keeps the strict rule
  p.dt_slide_lag = true;
  p.strain_end = 10;
  p.data_every = 0.01;
  p.frame_every = 0.1;
  p.sample_from = 0;
  p.lfdem_compat = true;
  p.apply_lfdem_compat();

  static const std::set<std::string> output_keys = {
      "out_data_particle", "out_data_interaction", "origin_zero_flow", "out_particle_stress",
      "out_binary_conf", "out_data_vel_components", "out_na_vel", "out_na_disp",
      "log_time_interval", "initial_log_time", "nb_output_data_log_time",
      "nb_output_config_log_time", "keep_input_strain", "out_data_default"};
  std::map<std::string, double> resolved;  // force-like values in F_R units, for references
  auto number = [&](const std::string& k, double& x, std::string& suf) {
    if (!split_number(raw[k].text, x, suf)) throw InputError(at(k) + "expected a number");
  };
  auto dimensionless = [&](const std::string& k) {
    double x;
    std::string s;
    number(k, x, s);
    if (!s.empty()) throw InputError(at(k) + "unexpected unit suffix '" + s + "'");
    return x;
  };
  auto boolean = [&](const std::string& k) {
    std::string v = raw[k].text;
    if (v == "true" || v == "1") return true;
    if (v == "false" || v == "0") return false;
    throw InputError(at(k) + "expected true or false");
  };
  // forces (kn, kt, kr, repulsion): to F_R units; references like 0.5kn resolved in order
  std::function<double(const std::string&, int)> force = [&](const std::string& k, int depth) -> double {
    if (resolved.count(k)) return resolved[k];
    if (depth > 8) throw InputError(at(k) + "circular reference");
    double x;
    std::string s;
    number(k, x, s);
    double v;
    if (s == "r" || s.empty()) {
      v = x;
      if (s.empty()) r.notes.push_back(k + " without a unit suffix taken in repulsion units (r)");
    } else if (s == "h") {
      if (!rate)
        throw InputError(at(k) + "hydrodynamic units ('h') for a force need rate control "
                                 "(the stress-controlled shear rate is not known in advance)");
      v = x * X;  // F_H = (gammadot/gammadot0) F_R
      r.notes.push_back(k + " = " + raw[k].text + " -> " + format_real(v) + " (F_H = " +
                        format_real(X) + " F_R)");
    } else if (s == "kn" || s == "kt" || s == "kr") {
      if (!raw.count(s)) throw InputError(at(k) + "refers to " + s + ", which is not set");
      v = x * force(s, depth + 1);
    } else {
      throw InputError(at(k) + "unsupported unit suffix '" + s + "' (supported: r, h, or a "
                               "reference such as 0.5kn)");
    }
    resolved[k] = v;
    return v;
  };
  auto duration = [&](const std::string& k, bool is_strain) {
    double x;
    std::string s;
    number(k, x, s);
    if (is_strain) {  // time_end, output intervals -> strain
      if (s == "h" || s.empty()) {
        if (s.empty()) r.notes.push_back(k + " without a unit suffix taken as strain (h)");
        return x;
      }
      if (s == "r") {
        if (!rate)
          throw InputError(at(k) + "a time in repulsion units cannot be converted to strain "
                                   "under stress control; give it in 'h' (strain) units");
        r.notes.push_back(k + " = " + raw[k].text + " -> strain " + format_real(x * X));
        return x * X;
      }
    } else {  // relaxation times -> t* (repulsion units)
      if (s == "r" || s.empty()) return x;
      if (s == "h") {
        if (!rate) throw InputError(at(k) + "a time in 'h' units needs rate control");
        return x / X;
      }
    }
    throw InputError(at(k) + "unsupported unit suffix '" + s + "'");
  };

  for (const auto& k : order) {
    const std::string& v = raw[k].text;
    if (output_keys.count(k)) { r.ignored.push_back(k); continue; }
    if (k == "lubrication_model") {
      if (v == "none" || v == "0") p.lubrication = LubModel::None;
      else if (v == "normal" || v == "1") p.lubrication = LubModel::Normal;
      else if (v == "tangential" || v == "2") p.lubrication = LubModel::Tangential;
      else throw InputError(at(k) + "expected none, normal or tangential");
    } else if (k == "friction_model") {
      double x = dimensionless(k);
      if (x == 0) p.friction = FrictionModel::None;
      else if (x == 1) p.friction = FrictionModel::Coulomb;
      else if (x == 3) p.friction = FrictionModel::Infinite;
      else { r.unsupported.push_back(k + " = " + v + " (critical-load friction is not implemented)"); }
    } else if (k == "mu_static") p.mu = dimensionless(k);
    else if (k == "mu_dynamic") p.mu_dynamic = dimensionless(k);
    else if (k == "mu_rolling") p.mu_rolling = dimensionless(k);
    else if (k == "kn" || k == "kt" || k == "kr") { /* resolved below */ }
    else if (k == "repulsion") set_term_value(p, "repulsion", "amplitude", force(k, 0));
    else if (k == "lub_max_gap") p.lub_max_gap = dimensionless(k);
    else if (k == "lub_reduce_parameter") p.lub_delta = dimensionless(k);
    else if (k == "sd_coeff") p.sd_coeff = dimensionless(k);
    else if (k == "contact_relaxation_time") p.contact_relaxation_time = duration(k, false);
    else if (k == "contact_relaxation_time_tan") p.contact_relaxation_time_tan = duration(k, false);
    else if (k == "repulsive_length") set_term_value(p, "repulsion", "length", dimensionless(k));
    else if (k == "integration_method") {
      double x = dimensionless(k);
      if (x == 0) p.integrator = Integrator::Euler;
      else if (x == 1) p.integrator = Integrator::PredictorCorrector;
      else throw InputError(at(k) + "expected 0 (Euler) or 1 (predictor-corrector)");
    } else if (k == "disp_max") p.disp_max = dimensionless(k);
    else if (k == "fixed_dt") {
      if (boolean(k)) r.unsupported.push_back("fixed_dt = true (only the adaptive time step is implemented)");
    } else if (k == "dt") {
      r.ignored.push_back(k + " (used by LF_DEM only with fixed_dt = true)");
    } else if (k == "time_end") p.strain_end = duration(k, true);
    else if (k == "time_interval_output_data") p.data_every = duration(k, true);
    else if (k == "time_interval_output_config") p.frame_every = duration(k, true);
    else r.unsupported.push_back(k + " = " + v + " (no equivalent in lfdem-kokkos)");
  }
  p.kn = raw.count("kn") ? force("kn", 0) : 2000.0;
  if (raw.count("kt")) p.kt = force("kt", 0);
  else { p.kt = 0.5 * p.kn; r.notes.push_back("kt = 0.5kn (LF_DEM default)"); }
  if (raw.count("kr")) p.kr = force("kr", 0);
  if (p.kr > 0 && p.mu_rolling == 0)
    r.notes.push_back("kr > 0 with mu_rolling = 0");

  if (!config_path.empty()) {
    InitialConfig c = read_lfdem_config(config_path);
    p.dim = c.dim;
    params_from_config(p, c, config_path);
    char buf[4096];
    if (::realpath(config_path.c_str(), buf)) p.init_file = buf;
    else p.init_file = config_path;
  } else {
    r.notes.push_back("no configuration given: [system] keeps the default system; set "
                      "[system].init_file (or use --config) to start from an LF_DEM configuration");
  }
  validate_params(p, param_path);
  return r;
}

// ---------------------------------------------------------------------------------------------
std::string convert_help() {
  return R"(usage: lfdem convert INPUT OUTPUT [options]

Converts between lfdem-kokkos HDF5 trajectories and LF_DEM's text formats, and from an LF_DEM
parameter file to a scene. The direction follows from the files:

  TRAJ.h5  CONF.dat         configuration of one frame (--frame K, default the last) in
                            LF_DEM's configuration format (header np1 np2 vf lx ly lz ...)
  TRAJ.h5  par_NAME.dat     every frame as an LF_DEM par_ file (centred frame, origin_zero_flow)
  TRAJ.h5  int_NAME.dat     every frame's contacts as an LF_DEM int_ file
  TRAJ.h5  data_NAME.dat    every observable row as an LF_DEM data_ file (LF_DEM's columns;
                            those we do not compute are written as n, LF_DEM's empty mark)
  TRAJ.h5  TRAJ.xdmf        XDMF description for ParaView (particles with radius, velocity,
                            omega, species; rigid_label with --analysis ANALYSIS.h5); it
                            refers to TRAJ.h5, which stays in place (`lfdem run` writes
                            one; an existing .xdmf/.xmf is replaced without --force)
  CONF.dat OUT.h5           an LF_DEM configuration as a one-frame trajectory (zero velocities)
  par_NAME.dat OUT.h5       LF_DEM par_ frames (and contacts with --int int_NAME.dat)
  PARAMS.txt SCENE.toml     an LF_DEM parameter file plus its control (-s / -r) as a scene
                            with [conventions].lfdem_compat = true; --config CONF.dat sets
                            the configuration it starts from (stored relative to SCENE)
  -s 100r CONF.dat PARAMS.txt [SCENE.toml]
                            the same in LF_DEM's own order (LF_DEM -s 100r CONF PARAMS); the
                            default SCENE is LF_DEM's run name,
                            CONF_PARAMS_stress100r_shear.toml, in the current folder

options:
  --to dat|par|int|data|h5|toml|xdmf  output kind when the OUTPUT name does not tell
  --analysis FILE           with xdmf: `lfdem analyze` output whose /frames/rigid_label to add
  --frame K                 frame index for a configuration (negative counts from the end)
  --int FILE                int_ file to read with a par_ file
  -s VALUE, --stress VALUE  LF_DEM stress control, e.g. -s 100r (sigma/sigma0 = 100)
  -r VALUE, --rate VALUE    LF_DEM rate control, e.g. -r 0.2r (gammadot/gammadot0 = 0.2)
  --config FILE             LF_DEM configuration the parameter file's run starts from: sets
                            dimension, N, phi, size ratio and [system].init_file
  --force                   replace an existing OUTPUT
  -h, --help                this text

Parameter files: 'key = value;' statements with /* */ and // comments; unit suffixes r
(repulsion) and h (hydrodynamic: strain for times, F_H for forces under rate control);
references such as kt = 0.5kn; repulsiveforce_length is read as repulsive_length. Output-only
keys are listed as ignored; keys without an lfdem-kokkos equivalent are reported as
UNSUPPORTED on stderr and in the scene's header comment.
)";
}

namespace {

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}
std::string basename_of(const std::string& p) {
  auto s = p.find_last_of('/');
  return s == std::string::npos ? p : p.substr(s + 1);
}
bool exists_file(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}
void refuse_overwrite(const std::string& out, bool force) {
  if (exists_file(out) && !force)
    throw InputError(out + ": output file exists; not overwriting it (use --force to replace it)");
}
void write_text_file(const std::string& out, const std::string& text) {
  std::ofstream f(out, std::ios::binary | std::ios::trunc);
  if (!f) throw InputError(out + ": cannot write");
  f << text;
  if (!f) throw InputError(out + ": write failed");
}
// Directory part of a path ("." when there is none).
std::string dirname_of(const std::string& p) {
  auto s = p.find_last_of('/');
  if (s == std::string::npos) return ".";
  return s == 0 ? "/" : p.substr(0, s);
}
// `target` as a path relative to the directory `from_dir` (both resolved with realpath; the
// target must exist). Falls back to the absolute target when a path cannot be resolved.
std::string relative_path(const std::string& from_dir, const std::string& target) {
  char a[PATH_MAX], b[PATH_MAX];
  if (!::realpath(from_dir.c_str(), a) || !::realpath(target.c_str(), b)) return target;
  auto split = [](const std::string& x) {
    std::vector<std::string> parts;
    std::string cur;
    for (char ch : x) {
      if (ch == '/') {
        if (!cur.empty()) parts.push_back(cur);
        cur.clear();
      } else {
        cur += ch;
      }
    }
    if (!cur.empty()) parts.push_back(cur);
    return parts;
  };
  const auto from = split(a), to = split(b);
  size_t k = 0;
  while (k < from.size() && k < to.size() && from[k] == to[k]) ++k;
  std::string r;
  for (size_t i = k; i < from.size(); ++i) r += "../";
  for (size_t i = k; i < to.size(); ++i) r += to[i] + (i + 1 < to.size() ? "/" : "");
  return r.empty() ? "." : r;
}
std::string stem_of(const std::string& p) {
  std::string b = basename_of(p);
  auto d = b.find_last_of('.');
  return d == std::string::npos || d == 0 ? b : b.substr(0, d);
}
bool looks_like_lfdem_config(const std::string& path) {
  std::ifstream f(path);
  std::string l;
  if (!std::getline(f, l)) return false;
  return l.rfind("# np1", 0) == 0 || l.rfind("# np", 0) == 0;
}

void write_trajectory(const std::string& out, const std::vector<HostFrame>& frames,
                      const std::string& scene, bool force) {
  TrajectoryWriter w;
  w.create(out, frames.front(), scene, program_version(), force);
  for (auto& f : frames) {
    Observables o = f.obs;
    o.step = f.step;
    o.time = f.time;
    o.strain = f.strain;
    w.write_observables(o);
    w.write_frame(f);
  }
  w.close();
}

}  // namespace

int convert_main(int argc, char** argv) {
  std::vector<std::string> pos;
  std::string to, int_path, control, config, analysis;
  int frame = -1;
  bool force = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto need = [&](const std::string& opt) -> std::string {
      if (i + 1 >= argc) throw InputError("" + opt + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") { std::cout << convert_help(); return 0; }
    else if (a == "--to") to = need(a);
    else if (a == "--frame") {
      std::string v = need(a);
      char* e = nullptr;
      long x = std::strtol(v.c_str(), &e, 10);
      if (e == v.c_str() || *e) throw InputError("--frame needs an integer, got '" + v + "'");
      frame = (int)x;
    } else if (a == "--int") int_path = need(a);
    else if (a == "--analysis") analysis = need(a);
    else if (a == "-s" || a == "--stress") control = "-s " + need(a);
    else if (a == "-r" || a == "--rate") control = "-r " + need(a);
    else if (a == "--config") config = need(a);
    else if (a == "--force") force = true;
    else if (!a.empty() && a[0] == '-') throw InputError("unknown option " + a + " (see lfdem convert --help)");
    else pos.push_back(a);
  }
  // LF_DEM's own order, `LF_DEM -s 100r CONF PARAMS`: lfdem convert -s 100r CONF PARAMS
  // [SCENE.toml] (default scene name: LF_DEM's run name, CONF_PARAMS_stress100r_shear.toml)
  auto is_output_name = [](const std::string& f) {
    const std::string b = basename_of(f);
    return ends_with(f, ".toml") || ends_with(f, ".h5") || ends_with(f, ".hdf5") ||
           b.rfind("par_", 0) == 0 || b.rfind("int_", 0) == 0 || b.rfind("data_", 0) == 0;
  };
  const bool lfdem_order = !control.empty() && (to.empty() || to == "toml") &&
                           (pos.size() == 2 || pos.size() == 3) && exists_file(pos[0]) &&
                           !is_hdf5_file(pos[0]) && looks_like_lfdem_config(pos[0]) &&
                           !is_output_name(pos[1]) && (pos.size() == 2 || ends_with(pos[2], ".toml"));
  if (lfdem_order) {
    if (!config.empty() && config != pos[0])
      throw InputError("two configurations given: " + pos[0] + " (LF_DEM's order -s VALUE CONF "
                       "PARAMS) and --config " + config);
    config = pos[0];
    std::string out_name;
    if (pos.size() == 3) {
      out_name = pos[2];
    } else {
      // LF_DEM names a run CONF_PARAMS_stress100r_shear (rate: _rate0.2r_shear)
      const std::string c = trim(control);
      const bool rate_ctl = c.rfind("-r", 0) == 0;
      out_name = stem_of(pos[0]) + "_" + stem_of(pos[1]) + "_" + (rate_ctl ? "rate" : "stress") +
                 trim(c.substr(2)) + "_shear.toml";
    }
    pos = {pos[1], out_name};
    to = "toml";
  }
  if (pos.size() != 2) {
    std::string got;
    for (auto& a : pos) got += " '" + a + "'";
    throw InputError("expected INPUT and OUTPUT, got " + std::to_string(pos.size()) + " file name" +
                     (pos.size() == 1 ? "" : "s") + (got.empty() ? "" : ":" + got) +
                     "; for an LF_DEM run write `lfdem convert PARAMS.txt SCENE.toml -s 100r "
                     "--config CONF.dat` or LF_DEM's order `lfdem convert -s 100r CONF.dat "
                     "PARAMS.txt [SCENE.toml]` (see lfdem convert --help)");
  }
  const std::string in = pos[0], out = pos[1];
  const std::string ob = basename_of(out);
  if (to.empty()) {
    if (ends_with(out, ".toml")) to = "toml";
    else if (ends_with(out, ".h5") || ends_with(out, ".hdf5")) to = "h5";
    else if (ends_with(out, ".xdmf") || ends_with(out, ".xmf")) to = "xdmf";
    else if (ob.rfind("par_", 0) == 0) to = "par";
    else if (ob.rfind("int_", 0) == 0) to = "int";
    else if (ob.rfind("data_", 0) == 0) to = "data";
    else if (ends_with(out, ".dat")) to = "dat";
    else throw InputError("cannot tell the output kind of '" + out + "'; use --to");
  }
  if (!exists_file(in)) throw InputError(in + ": no such file");
  // an XDMF file is a description of data kept elsewhere: replacing it loses nothing
  if (!(to == "xdmf" && (ends_with(out, ".xdmf") || ends_with(out, ".xmf")))) refuse_overwrite(out, force);
  if (!analysis.empty() && to != "xdmf")
    throw InputError("lfdem convert: --analysis goes with an xdmf output only");

  if (to == "toml") {
    if (control.empty())
      throw InputError("a parameter file needs its control, as LF_DEM's command line does: "
                       "`lfdem convert " + in + " " + out + " -s VALUEr` (stress) or `-r VALUEr` "
                       "(rate), and `--config CONF.dat` for the configuration it starts from");
    if (looks_like_lfdem_config(in))
      throw InputError(in + " is an LF_DEM configuration, not a parameter file; write `lfdem "
                       "convert PARAMS.txt " + out + " " + trim(control) + " --config " + in +
                       "` or LF_DEM's order `lfdem convert " + trim(control) + " " + in + " PARAMS.txt`");
    auto r = convert_lfdem_parameters(in, control, config);
    // the configuration relative to the scene file, so that a folder of scenes can be moved
    if (!r.params.init_file.empty())
      r.params.init_file = relative_path(dirname_of(out), r.params.init_file);
    std::ostringstream o;
    o << "# Converted by " << program_version() << " from the LF_DEM parameter file " << in
      << "\n# with control " << control << (config.empty() ? "" : " and configuration " + config) << ".\n";
    for (auto& n : r.notes) o << "# note: " << n << "\n";
    for (auto& n : r.ignored) o << "# ignored (output only): " << n << "\n";
    for (auto& n : r.unsupported) o << "# UNSUPPORTED (not converted): " << n << "\n";
    o << scene_to_toml(r.params);
    write_text_file(out, o.str());
    for (auto& n : r.unsupported) std::cerr << "lfdem convert: UNSUPPORTED LF_DEM key, not converted: " << n << "\n";
    if (config.empty())
      std::cerr << "lfdem convert: note: no configuration given (--config CONF.dat): the scene's "
                   "[system] falls back to the generated system (" << r.params.dim << "D, N = "
                << r.params.N << ", phi = " << r.params.phi << "), not an LF_DEM configuration\n";
    else
      std::cerr << "lfdem convert: the scene starts from " << config << " ([system].init_file = \""
                << r.params.init_file << "\", relative to the scene)\n";
    if (!r.ignored.empty()) {
      std::cerr << "lfdem convert: ignored output-only keys:";
      for (auto& n : r.ignored) std::cerr << " " << n;
      std::cerr << "\n";
    }
    std::cerr << "lfdem convert: wrote " << out << "\n";
    return 0;
  }
  if (is_hdf5_file(in)) {
    TrajectoryReader r(in);
    if (r.n_frames() == 0) throw InputError(in + ": the trajectory holds no frame");
    if (to == "dat") {
      HostFrame f;
      r.read_frame(frame, f);
      write_lfdem_config(out, frame_to_config(f));
    } else if (to == "par" || to == "int") {
      std::ofstream o(out, std::ios::trunc);
      if (!o) throw InputError(out + ": cannot write");
      // the target stress of a stress-controlled run, for LF_DEM's '# target stress' line
      double target = 0;
      try {
        SimParams sp = parse_scene(r.scene_toml(), in + " (/parameters@scene_toml)", "", false);
        if (sp.control == Control::Stress) target = sp.control_value;
      } catch (const InputError& e) {
        std::cerr << "lfdem convert: note: cannot read the trajectory's scene (" << e.what()
                  << "); the frames get no '# target stress' line\n";
      }
      HostFrame f;
      for (int t = 0; t < r.n_frames(); ++t) {
        r.read_frame(t, f);
        if (t == 0) (to == "par" ? write_par_header : write_int_header)(o, f, r.program_version());
        (to == "par" ? write_par_frame : write_int_frame)(o, f, target);
      }
      if (!o) throw InputError(out + ": write failed");
    } else if (to == "data") {
      std::ofstream o(out, std::ios::trunc);
      if (!o) throw InputError(out + ": cannot write");
      write_lfdem_data(o, r);
      if (!o) throw InputError(out + ": write failed");
    } else if (to == "xdmf") {
      int n = write_xdmf(in, out, analysis);
      std::cerr << "lfdem convert: wrote " << out << " (" << n << " frames of " << in << ")\n";
      return 0;
    } else {
      throw InputError("from an HDF5 trajectory the output must be dat, par, int, data or xdmf (--to " + to + ")");
    }
    std::cerr << "lfdem convert: wrote " << out << "\n";
    return 0;
  }
  if (to != "h5") throw InputError("from a text file the output must be .h5 or .toml");
  std::vector<HostFrame> frames;
  const std::string ib = basename_of(in);
  if (ib.rfind("par_", 0) == 0 || !int_path.empty()) {
    std::vector<std::string> notes;
    frames = read_lfdem_par(in, int_path, &notes);
    for (auto& n : notes) std::cerr << "lfdem convert: note: " << n << "\n";
  } else if (looks_like_lfdem_config(in)) {
    frames.push_back(config_to_frame(read_lfdem_config(in)));
  } else {
    throw InputError(in + ": not an LF_DEM configuration (first line '# np1 np2 vf ...') or par_ file");
  }
  SimParams p;
  p.dim = frames.front().dim;
  params_from_config(p, frame_to_config(frames.front()), in);
  p.lfdem_compat = true;
  p.apply_lfdem_compat();
  write_trajectory(out, frames, scene_to_toml(p), force);
  std::cerr << "lfdem convert: wrote " << out << " (" << frames.size() << " frame"
            << (frames.size() == 1 ? "" : "s") << ")\n";
  return 0;
}

}  // namespace lfdem
