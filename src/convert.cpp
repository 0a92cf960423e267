// Conversions between our HDF5 trajectories and LF_DEM's text formats; LF_DEM parameter files
// to scenes; `lfdem convert`.
#include "src/convert.hpp"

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
#include "src/errors.hpp"
#include "src/h5md.hpp"
#include "src/scene.hpp"
#include "src/xdmf.hpp"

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
    return frame_to_config(f);
  }
  std::ifstream test(path);
  if (!test) throw InputError(path + ": cannot open the initial configuration");
  return read_lfdem_config(path);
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
  o << "# data in repulsive units.\n";
}

void frame_line(std::ostream& o, const HostFrame& f) {
  double stress = f.obs.viscosity * f.shear_rate;
  o << "# " << f.strain << ' ' << f.shear_disp << ' ' << f.shear_rate << ' ' << stress << ' '
    << f.time << " \n";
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

void write_par_frame(std::ostream& o, const HostFrame& f) {
  auto old = o.precision(10);
  frame_line(o, f);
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

void write_int_frame(std::ostream& o, const HostFrame& f) {
  auto old = o.precision(10);
  frame_line(o, f);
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

std::vector<HostFrame> read_lfdem_par(const std::string& par_path, const std::string& int_path) {
  std::ifstream in(par_path);
  if (!in) throw InputError(par_path + ": cannot open the par_ file");
  int np = -1;
  double lx = -1, ly = -1, lz = -1;
  std::vector<HostFrame> frames;
  std::string line;
  int lineno = 0;
  std::vector<double> v;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    if (line[0] == '#') {
      std::string body = line.substr(1);
      std::istringstream h(body);
      std::string key;
      h >> key;
      if (key == "np") h >> np;
      else if (key == "Lx") h >> lx;
      else if (key == "Ly") h >> ly;
      else if (key == "Lz") h >> lz;
      else if (parse_numbers(body, v) && v.size() >= 4) {
        if (np <= 0 || lx <= 0 || lz <= 0 || ly < 0)
          throw InputError(par_path + ":" + std::to_string(lineno) +
                           ": frame before the np/Lx/Ly/Lz header lines");
        HostFrame f;
        f.dim = ly == 0 ? 2 : 3;
        f.N = np;
        f.lx = lx; f.ly = ly; f.lz = lz;
        f.strain = v[0];
        f.shear_disp = v[1];
        f.shear_rate = v[2];
        f.time = v.size() >= 5 ? v[4] : 0;
        f.obs.strain = f.strain;
        f.obs.time = f.time;
        f.obs.shear_rate = f.shear_rate;
        f.obs.viscosity = f.shear_rate != 0 ? v[3] / f.shear_rate : 0;
        f.step = (long)frames.size();
        f.obs.step = f.step;
        f.pos.assign(3 * np, 0); f.vel.assign(3 * np, 0); f.omega.assign(3 * np, 0);
        f.radius.assign(np, 0); f.species.assign(np, 0);
        frames.push_back(std::move(f));
        frames.back().c_state.reserve(0);
        // fill the particle lines
        int got = 0;
        HostFrame& F = frames.back();
        while (got < np && std::getline(in, line)) {
          ++lineno;
          if (line.empty()) continue;
          if (!parse_numbers(line, v) || v.size() < 11)
            throw InputError(par_path + ":" + std::to_string(lineno) +
                             ": expected 11 numbers (index radius x y z vx vy vz wx wy wz)");
          int i = (int)v[0];
          if (i < 0 || i >= np)
            throw InputError(par_path + ":" + std::to_string(lineno) + ": particle index " +
                             std::to_string(i) + " out of range");
          double x = v[2], y = v[3], z = v[4], vx = v[5];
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
          F.radius[i] = v[1];
          F.pos[3 * i] = x; F.pos[3 * i + 1] = y; F.pos[3 * i + 2] = z;
          F.vel[3 * i] = vx; F.vel[3 * i + 1] = v[6]; F.vel[3 * i + 2] = v[7];
          F.omega[3 * i] = v[8]; F.omega[3 * i + 1] = v[9]; F.omega[3 * i + 2] = v[10];
          ++got;
        }
        if (got < np)
          throw InputError(par_path + ": frame " + std::to_string(frames.size() - 1) +
                           " is truncated (" + std::to_string(got) + " of " + std::to_string(np) +
                           " particles)");
        double amin = *std::min_element(F.radius.begin(), F.radius.end());
        for (int i = 0; i < np; ++i) F.species[i] = F.radius[i] > amin * (1 + 1e-9);
      }
      continue;
    }
    throw InputError(par_path + ":" + std::to_string(lineno) +
                     ": particle line outside of a frame (missing '# strain ...' frame line)");
  }
  if (frames.empty()) throw InputError(par_path + ": no frame found (not an LF_DEM par_ file?)");
  if (int_path.empty()) return frames;

  std::ifstream ii(int_path);
  if (!ii) throw InputError(int_path + ": cannot open the int_ file");
  int t = -1;
  lineno = 0;
  while (std::getline(ii, line)) {
    ++lineno;
    if (line.empty()) continue;
    if (line[0] == '#') {
      if (parse_numbers(line.substr(1), v) && v.size() >= 4) {
        ++t;
        if (t >= (int)frames.size())
          throw InputError(int_path + ":" + std::to_string(lineno) + ": more frames than in " +
                           par_path);
        if (std::fabs(v[0] - frames[t].strain) > 1e-6 * std::max(1.0, std::fabs(v[0])))
          throw InputError(int_path + ":" + std::to_string(lineno) + ": frame strain " +
                           format_real(v[0]) + " does not match the par_ frame strain " +
                           format_real(frames[t].strain));
      }
      continue;
    }
    if (t < 0) throw InputError(int_path + ":" + std::to_string(lineno) + ": line before a frame line");
    if (!parse_numbers(line, v) || v.size() < 15)
      throw InputError(int_path + ":" + std::to_string(lineno) + ": expected 17 columns");
    int state = (int)v[2];
    if (state < 1) continue;
    HostFrame& F = frames[t];
    int i = (int)v[0], j = (int)v[1];
    if (i < 0 || j < 0 || i >= F.N || j >= F.N)
      throw InputError(int_path + ":" + std::to_string(lineno) + ": particle label out of range");
    if (i > j) std::swap(i, j);
    double dx = F.pos[3 * j] - F.pos[3 * i], dy = F.pos[3 * j + 1] - F.pos[3 * i + 1],
           dz = F.pos[3 * j + 2] - F.pos[3 * i + 2];
    int nx, ny, nz;
    box_of(F).min_image(dx, dy, dz, nx, ny, nz);
    F.c_p0.push_back(i);
    F.c_p1.push_back(j);
    F.c_state.push_back(state);
    F.c_fn.push_back(v[11]);
    double sgn = (int)v[0] > (int)v[1] ? -1.0 : 1.0;  // force on p0
    F.c_ft.insert(F.c_ft.end(), {sgn * v[12], sgn * v[13], sgn * v[14]});
    F.c_image.insert(F.c_image.end(), {nx, ny, nz});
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

  // LF_DEM defaults (spec §11), then the file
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
  p.repulsion = 1.0;
  p.repulsive_length = 0.05;
  p.integrator = Integrator::PredictorCorrector;
  p.disp_max = 1e-3;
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
    else if (k == "repulsion") p.repulsion = force(k, 0);
    else if (k == "lub_max_gap") p.lub_max_gap = dimensionless(k);
    else if (k == "lub_reduce_parameter") p.lub_delta = dimensionless(k);
    else if (k == "sd_coeff") p.sd_coeff = dimensionless(k);
    else if (k == "contact_relaxation_time") p.contact_relaxation_time = duration(k, false);
    else if (k == "contact_relaxation_time_tan") p.contact_relaxation_time_tan = duration(k, false);
    else if (k == "repulsive_length") p.repulsive_length = dimensionless(k);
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
  TRAJ.h5  TRAJ.xdmf        XDMF description for ParaView (particles with radius, velocity,
                            omega, species; rigid_label with --analysis ANALYSIS.h5); it
                            refers to TRAJ.h5, which stays in place (`lfdem run` writes
                            one; an existing .xdmf/.xmf is replaced without --force)
  CONF.dat OUT.h5           an LF_DEM configuration as a one-frame trajectory (zero velocities)
  par_NAME.dat OUT.h5       LF_DEM par_ frames (and contacts with --int int_NAME.dat)
  PARAMS.txt SCENE.toml     an LF_DEM parameter file plus its control (-s / -r) as a scene
                            with [conventions].lfdem_compat = true

options:
  --to dat|par|int|h5|toml|xdmf  output kind when the OUTPUT name does not tell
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
      if (i + 1 >= argc) throw InputError("lfdem convert: " + opt + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") { std::cout << convert_help(); return 0; }
    else if (a == "--to") to = need(a);
    else if (a == "--frame") {
      std::string v = need(a);
      char* e = nullptr;
      long x = std::strtol(v.c_str(), &e, 10);
      if (e == v.c_str() || *e) throw InputError("lfdem convert: --frame needs an integer, got '" + v + "'");
      frame = (int)x;
    } else if (a == "--int") int_path = need(a);
    else if (a == "--analysis") analysis = need(a);
    else if (a == "-s" || a == "--stress") control = "-s " + need(a);
    else if (a == "-r" || a == "--rate") control = "-r " + need(a);
    else if (a == "--config") config = need(a);
    else if (a == "--force") force = true;
    else if (!a.empty() && a[0] == '-') throw InputError("lfdem convert: unknown option " + a + " (see lfdem convert --help)");
    else pos.push_back(a);
  }
  if (pos.size() != 2) throw InputError("lfdem convert: expected INPUT and OUTPUT (see lfdem convert --help)");
  const std::string in = pos[0], out = pos[1];
  const std::string ob = basename_of(out);
  if (to.empty()) {
    if (ends_with(out, ".toml")) to = "toml";
    else if (ends_with(out, ".h5") || ends_with(out, ".hdf5")) to = "h5";
    else if (ends_with(out, ".xdmf") || ends_with(out, ".xmf")) to = "xdmf";
    else if (ob.rfind("par_", 0) == 0) to = "par";
    else if (ob.rfind("int_", 0) == 0) to = "int";
    else if (ends_with(out, ".dat")) to = "dat";
    else throw InputError("lfdem convert: cannot tell the output kind of '" + out + "'; use --to");
  }
  if (!exists_file(in)) throw InputError(in + ": no such file");
  // an XDMF file is a description of data kept elsewhere: replacing it loses nothing
  if (!(to == "xdmf" && (ends_with(out, ".xdmf") || ends_with(out, ".xmf")))) refuse_overwrite(out, force);
  if (!analysis.empty() && to != "xdmf")
    throw InputError("lfdem convert: --analysis goes with an xdmf output only");

  if (to == "toml") {
    if (control.empty()) throw InputError("lfdem convert: a parameter file needs its control, -s VALUEr or -r VALUEr");
    auto r = convert_lfdem_parameters(in, control, config);
    std::ostringstream o;
    o << "# Converted by " << program_version() << " from the LF_DEM parameter file " << in
      << "\n# with control " << control << (config.empty() ? "" : " and configuration " + config) << ".\n";
    for (auto& n : r.notes) o << "# note: " << n << "\n";
    for (auto& n : r.ignored) o << "# ignored (output only): " << n << "\n";
    for (auto& n : r.unsupported) o << "# UNSUPPORTED (not converted): " << n << "\n";
    o << scene_to_toml(r.params);
    write_text_file(out, o.str());
    for (auto& n : r.unsupported) std::cerr << "lfdem convert: UNSUPPORTED LF_DEM key, not converted: " << n << "\n";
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
      HostFrame f;
      for (int t = 0; t < r.n_frames(); ++t) {
        r.read_frame(t, f);
        if (t == 0) (to == "par" ? write_par_header : write_int_header)(o, f, r.program_version());
        (to == "par" ? write_par_frame : write_int_frame)(o, f);
      }
      if (!o) throw InputError(out + ": write failed");
    } else if (to == "xdmf") {
      int n = write_xdmf(in, out, analysis);
      std::cerr << "lfdem convert: wrote " << out << " (" << n << " frames of " << in << ")\n";
      return 0;
    } else {
      throw InputError("lfdem convert: from an HDF5 trajectory the output must be dat, par, int or xdmf");
    }
    std::cerr << "lfdem convert: wrote " << out << "\n";
    return 0;
  }
  if (to != "h5") throw InputError("lfdem convert: from a text file the output must be .h5 or .toml");
  std::vector<HostFrame> frames;
  const std::string ib = basename_of(in);
  if (ib.rfind("par_", 0) == 0 || !int_path.empty()) {
    frames = read_lfdem_par(in, int_path);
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
