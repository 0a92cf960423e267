// `lfdem sweep` (see sweep.hpp): sweep file -> state points -> child `lfdem run` / `lfdem analyze`
// processes, Slurm job-array scripts, and `collect` into sweep.csv / sweep.h5.
#include "src/app/sweep.hpp"

#include <toml++/toml.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <deque>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include "src/core/errors.hpp"
#include "src/io/file_guard.hpp"
#include "src/progress.hpp"
#include "src/scene.hpp"
#include "src/app/sweep_collect.hpp"

namespace lfdem {

namespace {

// ------------------------------------------------------------------------------ small helpers
bool path_exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}
bool is_dir(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}
void make_dirs(const std::string& p) {
  std::string cur;
  std::stringstream ss(p);
  std::string part;
  if (!p.empty() && p[0] == '/') cur = "/";
  while (std::getline(ss, part, '/')) {
    if (part.empty()) continue;
    cur += part + "/";
    if (::mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST)
      throw InputError(cur + ": cannot create directory: " + std::strerror(errno));
  }
}
std::string dirname_of(const std::string& p) {
  auto s = p.find_last_of('/');
  return s == std::string::npos ? "." : (s == 0 ? "/" : p.substr(0, s));
}
std::string absolute(const std::string& p) {
  if (!p.empty() && p[0] == '/') return p;
  char buf[PATH_MAX];
  if (!::getcwd(buf, sizeof buf)) return p;
  return std::string(buf) + "/" + p;
}
std::string read_text(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  if (!f) return "";
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
// write PATH.tmp, then rename (readers never see half a file)
void write_atomic(const std::string& p, const std::string& text) {
  std::string tmp = p + ".tmp." + std::to_string((long)::getpid());
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << text;
    f.flush();
    if (!f) {
      ::unlink(tmp.c_str());
      throw InputError(p + ": cannot write: " + std::strerror(errno));
    }
  }
  if (std::rename(tmp.c_str(), p.c_str()) != 0) {
    ::unlink(tmp.c_str());
    throw InputError(p + ": cannot write: " + std::strerror(errno));
  }
}
std::string now_iso() {
  std::time_t t = std::time(nullptr);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return b;
}
std::string self_exe() {
  char buf[PATH_MAX];
  ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) throw InputError("cannot find the lfdem executable (/proc/self/exe)");
  buf[n] = 0;
  return buf;
}
std::string hostname() {
  char b[256] = {0};
  ::gethostname(b, sizeof b - 1);
  return b;
}
// value text of a TOML scalar as an override's right-hand side
std::string node_text(const toml::node& n) {
  if (auto s = n.as_string()) {
    std::string out = "\"";
    for (char c : s->get()) {
      if (c == '"' || c == '\\') out += '\\';
      out += c;
    }
    return out + "\"";
  }
  if (auto d = n.as_floating_point()) return format_real(d->get());
  if (auto i = n.as_integer()) return std::to_string(i->get());
  if (auto b = n.as_boolean()) return b->get() ? "true" : "false";
  throw InputError("not a scalar");
}
// compact value text for folder names: 0.72 -> 0.72, 100.0 -> 100, "rate" -> rate
std::string name_text(const toml::node& n) {
  std::string s;
  if (auto d = n.as_floating_point()) {
    char b[64];
    std::snprintf(b, sizeof b, "%.10g", d->get());
    s = b;
  } else if (auto st = n.as_string()) {
    s = st->get();
  } else {
    s = node_text(n);
  }
  std::string out;
  for (char c : s) out += (std::isalnum((unsigned char)c) || c == '.' || c == '-' || c == '+') ? c : '_';
  return out;
}
std::string where(const std::string& file, const toml::source_region& r) {
  return r.begin.line > 0 ? file + ":" + std::to_string(r.begin.line) + ":" +
                                std::to_string(r.begin.column) + ": "
                          : file + ": ";
}

// ----------------------------------------------------------------------------- the sweep spec
struct Axis {
  std::string key;  // "section.key"
  std::string short_name;
  std::vector<std::string> values;  // override texts
  std::vector<std::string> names;   // folder-name texts
  int line = 0;
};

struct Point {
  int index = 0;
  std::string name;
  std::vector<std::string> overrides;  // [set] + axis values
  std::vector<std::pair<std::string, std::string>> values;  // axis key -> value text
  SimParams params;
};

struct SlurmOpts {
  std::string partition, account, time = "24:00:00";
  int max_running = 0;
  std::vector<std::string> modules, extra;
};

struct Spec {
  std::string file, file_text, dir;
  std::string base_source, base_text, base_dir;  // base scene text and where it came from
  std::vector<std::string> set;                  // [set] overrides
  std::vector<Axis> axes;
  double strain = 0, from_strain = 2.0;
  int threads = 1;
  SlurmOpts slurm;
  std::vector<Point> points;
  std::string identity;  // resolved base scene, without the run length
};

// the resolved scene without [run].strain / [run].sample_from (which a sweep may change)
std::string scene_identity(const SimParams& p) {
  std::istringstream in(scene_to_toml(p));
  std::string line, out, section;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '[') section = line;
    if (section == "[run]" && (line.rfind("strain =", 0) == 0 || line.rfind("sample_from =", 0) == 0))
      continue;
    // how the preconditioner is split over threads, like the thread count itself: not what is
    // solved nor to which tolerance (its default changed from 16384 to 1000 in session 10, to 0,
    // auto, in session 16)
    if (section == "[solver]" && line.rfind("ic0_chunk =", 0) == 0) continue;
    if (section == "[run]" && line.rfind("serial_below =", 0) == 0) continue;  // the same kind of key
    if (section == "[solver]" && line.rfind("columns_apart =", 0) == 0) continue;  // and this
    // the IC(0) breakdown remedy: like the preconditioner, not what is solved nor to which
    // tolerance (a point made before the key resumes with shifts, as it ran: src/scene.cpp)
    if (section == "[solver]" && line.rfind("ic0_local_pivots =", 0) == 0) continue;
    // CG's initial guess: the same stopping rule from another starting point (src/scene.cpp:
    // a point made before the key resumes with the last solution as the guess)
    if (section == "[solver]" && line.rfind("cg_guess_history =", 0) == 0) continue;
    // how CG's row loops are spread over threads: the same solve (other rounding, like the
    // thread count)
    if (section == "[solver]" && line.rfind("cg_team =", 0) == 0) continue;
    // whether a step follows the machine's load onto one thread: the same kind of key
    if (section == "[run]" && line.rfind("adapt_threads =", 0) == 0) continue;
    if (!line.empty() && line[0] == '#') continue;
    out += line + "\n";
  }
  return out;
}

Spec read_spec(const std::string& path, const std::string& dir_opt) {
  Spec s;
  s.file = path;
  if (is_dir(path)) throw InputError(path + ": is a directory, not a sweep file");
  s.file_text = read_text(path);
  if (s.file_text.empty() && !path_exists(path)) throw InputError(path + ": cannot open sweep file");
  toml::table root;
  try {
    root = toml::parse(s.file_text, path);
  } catch (const toml::parse_error& e) {
    throw InputError(where(path, e.source()) + "TOML syntax error: " + std::string(e.description()));
  }
  const std::string sdir = dirname_of(path);
  static const std::set<std::string> known = {"base", "dir", "replicas", "set", "axes", "run", "analysis", "slurm"};
  for (auto&& [k, v] : root)
    if (!known.count(std::string(k.str())))
      throw InputError(where(path, k.source()) + "unknown key '" + std::string(k.str()) +
                       "' (a sweep file has base, dir, replicas, [set], [axes], [run], [analysis], [slurm])");
  // base
  if (auto b = root.get("base")) {
    if (auto bs = b->as_string()) {
      std::string bp = bs->get();
      if (bp.empty() || bp[0] != '/') bp = sdir + "/" + bp;
      s.base_source = bp;
      s.base_dir = dirname_of(bp);
      if (is_dir(bp)) throw InputError(where(path, b->source()) + "base = \"" + bs->get() + "\" is a directory");
      s.base_text = read_text(bp);
      if (!path_exists(bp)) throw InputError(where(path, b->source()) + "base = \"" + bs->get() + "\": cannot open " + bp);
    } else if (auto bt = b->as_table()) {
      std::ostringstream o;
      o << *bt;
      s.base_text = o.str();
      s.base_source = path + " [base]";
      s.base_dir = sdir;
    } else {
      throw InputError(where(path, b->source()) + "base must be a scene file name or a table of scene sections");
    }
  } else {
    s.base_text = default_scene_toml();
    s.base_source = "<embedded default scene>";
  }
  // [set]
  if (auto st = root.get("set")) {
    if (!st->as_table()) throw InputError(where(path, st->source()) + "[set] must be a table of \"section.key\" = value");
    for (auto&& [k, v] : *st->as_table()) {
      if (!v.is_value()) throw InputError(where(path, v.source()) + "[set] \"" + std::string(k.str()) + "\" must be a single value");
      s.set.push_back(std::string(k.str()) + "=" + node_text(v));
    }
  }
  // [axes]
  if (auto ax = root.get("axes")) {
    if (!ax->as_table()) throw InputError(where(path, ax->source()) + "[axes] must be a table of \"section.key\" = [values]");
    for (auto&& [k, v] : *ax->as_table()) {
      Axis a;
      a.key = std::string(k.str());
      a.line = (int)k.source().begin.line;
      try {
        parse_override(a.key + "=0");
      } catch (const InputError& e) {
        std::string m = e.what();
        auto c = m.find(": ");
        throw InputError(where(path, k.source()) + "[axes] \"" + a.key + "\": " + (c == std::string::npos ? m : m.substr(c + 2)));
      }
      auto arr = v.as_array();
      if (!arr || arr->empty())
        throw InputError(where(path, v.source()) + "[axes] \"" + a.key + "\" must be a non-empty array of values");
      for (auto& e : *arr) {
        if (!e.is_value()) throw InputError(where(path, e.source()) + "[axes] \"" + a.key + "\": values must be numbers, strings or booleans");
        a.values.push_back(node_text(e));
        a.names.push_back(name_text(e));
      }
      std::set<std::string> uniq(a.names.begin(), a.names.end());
      if (uniq.size() != a.names.size())
        throw InputError(where(path, v.source()) + "[axes] \"" + a.key + "\" repeats a value");
      s.axes.push_back(a);
    }
  }
  std::sort(s.axes.begin(), s.axes.end(), [](const Axis& a, const Axis& b) { return a.line < b.line; });
  // replicas -> seed axis
  if (auto r = root.get("replicas")) {
    if (!r->is_integer() || r->as_integer()->get() < 1)
      throw InputError(where(path, r->source()) + "replicas must be an integer >= 1");
    for (auto& a : s.axes)
      if (a.key == "system.seed") throw InputError(where(path, r->source()) + "replicas and an axis \"system.seed\" both given");
    long long nr = r->as_integer()->get();
    SimParams b = parse_scene(s.base_text, s.base_source, s.base_dir, true, s.set);
    Axis a;
    a.key = "system.seed";
    for (long long i = 0; i < nr; ++i) {
      a.values.push_back(std::to_string((long long)b.seed + i));
      a.names.push_back(std::to_string((long long)b.seed + i));
    }
    s.axes.push_back(a);
  }
  // short names for folder names: the key, or section_key when two axes share a key
  for (auto& a : s.axes) {
    std::string k = a.key.substr(a.key.find('.') + 1);
    int same = 0;
    for (auto& b : s.axes) same += b.key.substr(b.key.find('.') + 1) == k;
    a.short_name = same > 1 ? a.key.substr(0, a.key.find('.')) + "_" + k : k;
  }
  // [run], [analysis]
  auto get_real = [&](const char* sec, const char* key, double& out, bool required) {
    auto t = root.get(sec);
    const toml::node* n = t && t->as_table() ? t->as_table()->get(key) : nullptr;
    if (!n) {
      if (required)
        throw InputError(path + ": [" + sec + "] " + key + " is required (the strain every point runs to)");
      return;
    }
    if (!n->is_number()) throw InputError(where(path, n->source()) + "[" + sec + "] " + key + " must be a number");
    out = n->is_integer() ? (double)n->as_integer()->get() : n->as_floating_point()->get();
    if (!(out >= 0) || !std::isfinite(out)) throw InputError(where(path, n->source()) + "[" + sec + "] " + key + " must be >= 0");
  };
  get_real("run", "strain", s.strain, true);
  if (!(s.strain > 0)) throw InputError(path + ": [run] strain must be > 0");
  get_real("analysis", "from_strain", s.from_strain, false);
  for (const char* sec : {"run", "analysis"})
    if (auto t = root.get(sec); t && t->as_table())
      for (auto&& [k, v] : *t->as_table()) {
        std::string kk(k.str());
        if (!((std::string(sec) == "run" && kk == "strain") || (std::string(sec) == "analysis" && kk == "from_strain")))
          throw InputError(where(path, k.source()) + "unknown key '" + kk + "' in [" + sec + "]");
      }
  if (s.from_strain >= s.strain)
    throw InputError(path + ": [analysis] from_strain = " + format_real(s.from_strain) +
                     " is not below [run] strain = " + format_real(s.strain) +
                     ": no steady-state window would be sampled; raise [run] strain (the paper "
                     "samples strain > 2 of runs to strain >= 4) or lower from_strain");
  // [slurm]
  if (auto t = root.get("slurm")) {
    if (!t->as_table()) throw InputError(where(path, t->source()) + "[slurm] must be a table");
    for (auto&& [k, v] : *t->as_table()) {
      std::string kk(k.str());
      auto str = [&](std::string& out) {
        if (!v.is_string()) throw InputError(where(path, v.source()) + "[slurm] " + kk + " must be a string");
        out = v.as_string()->get();
      };
      auto strs = [&](std::vector<std::string>& out) {
        if (!v.as_array()) throw InputError(where(path, v.source()) + "[slurm] " + kk + " must be an array of strings");
        for (auto& e : *v.as_array()) {
          if (!e.is_string()) throw InputError(where(path, e.source()) + "[slurm] " + kk + " must be an array of strings");
          out.push_back(e.as_string()->get());
        }
      };
      if (kk == "partition") str(s.slurm.partition);
      else if (kk == "account") str(s.slurm.account);
      else if (kk == "time") str(s.slurm.time);
      else if (kk == "modules") strs(s.slurm.modules);
      else if (kk == "extra") strs(s.slurm.extra);
      else if (kk == "max_running" || kk == "threads") {
        if (!v.is_integer() || v.as_integer()->get() < (kk == "threads" ? 1 : 0))
          throw InputError(where(path, v.source()) + "[slurm] " + kk + " must be an integer >= " + (kk == "threads" ? "1" : "0"));
        (kk == "threads" ? s.threads : s.slurm.max_running) = (int)v.as_integer()->get();
      } else
        throw InputError(where(path, k.source()) + "unknown key '" + kk +
                         "' in [slurm] (partition, account, time, max_running, threads, modules, extra)");
    }
  }
  // folder
  if (!dir_opt.empty()) s.dir = dir_opt;
  else if (auto d = root.get("dir")) {
    if (!d->is_string()) throw InputError(where(path, d->source()) + "dir must be a string");
    s.dir = d->as_string()->get();
    if (s.dir.empty() || s.dir[0] != '/') s.dir = sdir + "/" + s.dir;
  } else {
    std::string b = path.substr(path.find_last_of('/') == std::string::npos ? 0 : path.find_last_of('/') + 1);
    if (b.size() > 5 && b.compare(b.size() - 5, 5, ".toml") == 0) b.resize(b.size() - 5);
    s.dir = sdir + "/" + b;
  }
  if (s.dir == path) throw InputError(path + ": the sweep folder cannot be the sweep file itself");
  s.dir = absolute(s.dir);
  // base identity
  {
    SimParams b = parse_scene(s.base_text, s.base_source, s.base_dir, true, s.set);
    s.identity = scene_identity(b);
  }
  // points: cartesian product, first axis outermost
  size_t total = 1;
  for (auto& a : s.axes) total *= a.values.size();
  if (total > 100000) throw InputError(path + ": " + std::to_string(total) + " state points: more than 100000");
  for (size_t i = 0; i < total; ++i) {
    Point p;
    p.index = (int)i;
    p.overrides = s.set;
    size_t rem = i;
    std::vector<size_t> idx(s.axes.size());
    for (size_t k = s.axes.size(); k-- > 0;) {
      idx[k] = rem % s.axes[k].values.size();
      rem /= s.axes[k].values.size();
    }
    for (size_t k = 0; k < s.axes.size(); ++k) {
      const Axis& a = s.axes[k];
      p.overrides.push_back(a.key + "=" + a.values[idx[k]]);
      p.values.push_back({a.key, a.values[idx[k]]});
      p.name += (k ? "_" : "") + a.short_name + a.names[idx[k]];
    }
    if (p.name.empty()) p.name = "point";
    try {
      p.params = parse_scene(s.base_text, s.base_source, s.base_dir, true, p.overrides);
    } catch (const InputError& e) {
      throw InputError(path + ": state point " + p.name + ": " + e.what());
    }
    p.params.strain_end = s.strain;
    p.params.sample_from = std::min(s.from_strain, s.strain);
    s.points.push_back(std::move(p));
  }
  return s;
}

// ----------------------------------------------------------------------------- point status
struct Status {
  std::string state = "pending";  // pending running interrupted done jammed diverged failed
  double strain = 0, target = 0, wall_s = 0, s_per_strain = 0;
  int rc = 0;
  std::string analysis = "none", message, host, updated;
};

Status read_status_file(const std::string& path) {
  Status st;
  std::string text = read_text(path);
  if (text.empty()) return st;
  try {
    toml::table t = toml::parse(text, path);
    st.state = t["state"].value_or(std::string("pending"));
    st.strain = t["strain"].value_or(0.0);
    st.target = t["target_strain"].value_or(0.0);
    st.wall_s = t["wall_s"].value_or(0.0);
    st.s_per_strain = t["s_per_strain"].value_or(0.0);
    st.rc = (int)t["rc"].value_or(0LL);
    st.analysis = t["analysis"].value_or(std::string("none"));
    st.message = t["message"].value_or(std::string());
    st.host = t["host"].value_or(std::string());
    st.updated = t["updated"].value_or(std::string());
  } catch (const toml::parse_error&) {
    st.state = "pending";
  }
  return st;
}

void write_status_file(const std::string& path, const Status& st) {
  toml::table t;
  t.insert("state", st.state);
  t.insert("strain", st.strain);
  t.insert("target_strain", st.target);
  t.insert("wall_s", st.wall_s);
  t.insert("s_per_strain", st.s_per_strain);
  t.insert("rc", (long long)st.rc);
  t.insert("analysis", st.analysis);
  t.insert("message", st.message);
  t.insert("host", st.host);
  t.insert("updated", now_iso());
  std::ostringstream o;
  o << "# lfdem sweep: outcome of this state point\n" << t << "\n";
  write_atomic(path, o.str());
}

struct Progress_ {
  std::string state;
  double strain = 0, begin = 0, end = 0, wall = 0;
  bool ok = false;
};
Progress_ read_progress(const std::string& path) {
  Progress_ p;
  std::string text = read_text(path);
  if (text.empty()) return p;
  try {
    toml::table t = toml::parse(text, path);
    p.state = t["state"].value_or(std::string());
    p.strain = t["strain"].value_or(0.0);
    p.begin = t["strain_begin"].value_or(0.0);
    p.end = t["strain_end"].value_or(0.0);
    p.wall = t["wall_s"].value_or(0.0);
    p.ok = true;
  } catch (const toml::parse_error&) {
  }
  return p;
}

bool finished_state(const std::string& s) { return s == "done" || s == "jammed" || s == "diverged"; }

// ----------------------------------------------------------------------------- the folder
std::string pdir(const Spec& s, const Point& p) { return s.dir + "/points/" + p.name; }

// "[section]key" -> value of a resolved scene text
std::map<std::string, std::string> scene_keys(const std::string& text) {
  std::istringstream in(text);
  std::map<std::string, std::string> m;
  std::string line, sec;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '[') { sec = line; continue; }
    auto eq = line.find(" = ");
    if (eq != std::string::npos) m[sec + line.substr(0, eq)] = line.substr(eq + 3);
  }
  return m;
}

std::string diff_lines(const std::string& was, const std::string& now) {
  auto ma = scene_keys(was), mb = scene_keys(now);
  std::string out;
  int n = 0;
  std::set<std::string> keys;
  for (auto& [k, v] : ma) keys.insert(k);
  for (auto& [k, v] : mb) keys.insert(k);
  for (auto& k : keys) {
    std::string x = ma.count(k) ? ma[k] : "(absent)", y = mb.count(k) ? mb[k] : "(absent)";
    if (x == y) continue;
    if (n++ < 6) out += "\n    " + k + ": " + x + " in the folder, " + y + " now";
  }
  if (n > 6) out += "\n    ... and " + std::to_string(n - 6) + " more";
  return out;
}

// Creates or checks the sweep folder. Refuses a base scene that resolves differently.
// With write = false (--status) it only checks, and writes nothing.
// A point's scene.toml is rewritten only when it resolves to another scene than the sweep asks
// now (a work-split key such as ic0_chunk changed): a file written by an older lfdem, which lacks
// the keys added since, is left as it is, so that an older binary still running the folder can
// read it (session 10: `--status` of a newer binary rewrote them and the older one then failed
// every point it started on an unknown key).
void prepare_folder(const Spec& s, bool write) {
  const std::string idf = s.dir + "/base_scene.toml";
  if (is_dir(s.dir) && path_exists(idf)) {
    std::string was = read_text(idf);
    if (was != s.identity) {
      // compare by value: a folder made by an older lfdem lacks the keys added since, which
      // then take their defaults (the same physics), so parse it with today's key table
      try {
        was = scene_identity(parse_scene(was, idf, s.dir, false));
      } catch (const InputError&) {
        // not parseable today: compare the text as it is
      }
    }
    if (was != s.identity)
      throw InputError(s.dir + ": this sweep folder was made from a different base scene; "
                       "refusing to mix two physics in one folder. Differences:" +
                       diff_lines(was, s.identity) +
                       "\n  Use another folder (-d DIR or dir = ...) for the new base scene, or "
                       "restore the old one.");
  } else if (is_dir(s.dir) && path_exists(s.dir + "/points")) {
    throw InputError(s.dir + ": has points/ but no base_scene.toml: not a sweep folder of this "
                     "program (or damaged); use another folder");
  }
  if (write) {
    make_dirs(s.dir + "/points");
    if (!path_exists(idf)) write_atomic(idf, s.identity);
    if (!path_exists(s.dir + "/sweep.toml") || read_text(s.dir + "/sweep.toml") != s.file_text)
      write_atomic(s.dir + "/sweep.toml", s.file_text);
  }
  for (const auto& p : s.points) {
    const std::string d = pdir(s, p);
    const std::string sf = d + "/scene.toml";
    const std::string now = scene_to_toml(p.params);
    if (path_exists(sf)) {
      std::string was = read_text(sf);
      if (was == now) continue;
      SimParams pw = parse_scene(was, sf, d, false);
      if (scene_identity(pw) != scene_identity(p.params))
        throw InputError(sf + ": the scene of state point " + p.name + " differs from what the sweep "
                         "file asks now:" + diff_lines(scene_identity(pw), scene_identity(p.params)) +
                         "\n  Use another folder for the changed sweep.");
      if (scene_to_toml(pw) == now) continue;  // the same scene in older words: keep it
    }
    if (!write) continue;
    make_dirs(d);
    write_atomic(sf, now);
  }
}

// Lock of one point (held while a process runs it; inherited by its child processes).
int try_lock_point(const std::string& d) {
  int fd = ::open((d + "/.lock").c_str(), O_RDWR | O_CREAT, 0644);
  if (fd < 0) throw InputError(d + "/.lock: cannot open: " + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return -1;
  }
  std::string who = std::to_string((long)::getpid()) + "@" + hostname() + "\n";
  if (::ftruncate(fd, 0) == 0) (void)!::write(fd, who.data(), who.size());
  return fd;
}
// Whether another process holds the point's lock (probed read-only: the lock file is not created
// nor written).
bool point_locked(const std::string& d) {
  int fd = ::open((d + "/.lock").c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool held = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);
  return held;
}
std::string lock_holder(const std::string& d) {
  std::string t = read_text(d + "/.lock");
  while (!t.empty() && (t.back() == '\n' || t.back() == ' ')) t.pop_back();
  return t.empty() ? "another process" : "process " + t;
}

// The manifest: what was asked and each point's outcome (from the status files).
void write_manifest(const Spec& s) {
  toml::table t;
  t.insert("sweep_file", absolute(s.file));
  t.insert("base_scene", s.base_source);
  t.insert("updated", now_iso());
  t.insert("strain", s.strain);
  t.insert("from_strain", s.from_strain);
  toml::array axes;
  for (auto& a : s.axes) axes.push_back(a.key);
  t.insert("axes", axes);
  toml::array pts;
  int done = 0;
  for (const auto& p : s.points) {
    Status st = read_status_file(pdir(s, p) + "/status.toml");
    Progress_ pr = read_progress(pdir(s, p) + "/progress.toml");
    toml::table e;
    e.insert("index", (long long)p.index);
    e.insert("name", p.name);
    toml::table vals;
    for (auto& [k, v] : p.values) {
      toml::table tmp = toml::parse("v = " + v);
      vals.insert(k, *tmp.get("v"));
    }
    e.insert("values", vals);
    std::string state = st.state;
    if (state == "pending" && pr.ok && !pr.state.empty()) state = pr.state == "running" ? "running" : pr.state;
    e.insert("state", state);
    e.insert("strain", std::max(st.strain, pr.ok ? pr.strain : 0.0));
    e.insert("wall_s", st.wall_s);
    e.insert("s_per_strain", st.s_per_strain);
    if (!st.message.empty()) e.insert("message", st.message);
    pts.push_back(e);
    done += (finished_state(st.state) && st.strain >= s.strain - 1e-9) || st.state == "jammed";
  }
  t.insert("points_total", (long long)s.points.size());
  t.insert("points_finished", (long long)done);
  t.insert("point", pts);
  std::ostringstream o;
  o << "# lfdem sweep manifest: regenerated from points/*/status.toml by every `lfdem sweep`\n"
    << t << "\n";
  std::string lock = s.dir + "/.manifest.lock";
  int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd >= 0) ::flock(fd, LOCK_EX);
  try {
    write_atomic(s.dir + "/manifest.toml", o.str());
  } catch (...) {
    if (fd >= 0) ::close(fd);
    throw;
  }
  if (fd >= 0) ::close(fd);
}

// What a point needs now: nothing (finished), a fresh run, or a continuation.
enum class Need { Nothing, Fresh, Continue, Analyze };
Need point_need(const Spec& s, const Point& p, Status& st) {
  const std::string d = pdir(s, p);
  st = read_status_file(d + "/status.toml");
  const bool ckpt = path_exists(d + "/traj.ckpt.h5") && path_exists(d + "/traj.h5");
  if (st.state == "jammed" || st.state == "diverged") return Need::Nothing;
  if (st.state == "done") {
    if (st.strain < s.strain - 1e-9 * std::max(1.0, s.strain)) return ckpt ? Need::Continue : Need::Fresh;
    if (st.analysis != "ok" && st.strain > s.from_strain) return Need::Analyze;
    return Need::Nothing;
  }
  return ckpt ? Need::Continue : Need::Fresh;
}

// ----------------------------------------------------------------------------- child processes
volatile sig_atomic_t g_sweep_signal = 0;
extern "C" void on_sweep_signal(int s) { g_sweep_signal = s; }

struct Child {
  pid_t pid = -1;
  int lock_fd = -1;
  size_t point = 0;
  enum Phase { Run, Analyze } phase = Run;
  bool continued = false;
  double strain_at_start = 0;
  long long progress_mtime = -1;  // of progress.toml when the child was started
  std::chrono::steady_clock::time_point t0;
  std::deque<std::pair<double, double>> samples;  // (seconds since t0, strain)
};

pid_t spawn(const std::vector<std::string>& args, const std::string& cwd, const std::string& log,
            const std::string& out, int threads, const std::vector<int>& close_fds) {
  pid_t pid = ::fork();
  if (pid < 0) throw InputError(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);  // the sweep died: checkpoint and stop
    if (::getppid() == 1) _exit(125);
    for (int fd : close_fds) ::close(fd);
    if (::chdir(cwd.c_str()) != 0) _exit(126);
    int lf = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    int of = out.empty() ? lf : ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (lf >= 0) ::dup2(lf, 2);
    if (of >= 0) ::dup2(of, 1);
    int nul = ::open("/dev/null", O_RDONLY);
    if (nul >= 0) ::dup2(nul, 0);
    std::string th = std::to_string(threads);
    ::setenv("OMP_NUM_THREADS", th.c_str(), 1);
    ::unsetenv("KOKKOS_NUM_THREADS");
    // the sweep chose the count (src/omp_env.hpp: these would say it did not)
    ::unsetenv("LFDEM_OMP_THREADS_AUTO");
    ::unsetenv("LFDEM_OMP_START_SINGLE");
    if (!std::getenv("OMP_PROC_BIND")) ::setenv("OMP_PROC_BIND", "false", 1);
    std::vector<char*> av;
    for (auto& a : args) av.push_back(const_cast<char*>(a.c_str()));
    av.push_back(nullptr);
    ::execv(av[0], av.data());
    _exit(127);
  }
  return pid;
}

void append_log(const std::string& log, const std::string& line) {
  std::ofstream f(log, std::ios::app);
  f << line << "\n";
}

std::string last_lines(const std::string& path, int n) {
  std::string t = read_text(path);
  std::vector<std::string> lines;
  std::istringstream in(t);
  std::string l;
  while (std::getline(in, l))
    if (!l.empty()) lines.push_back(l);
  std::string out;
  for (size_t i = lines.size() > (size_t)n ? lines.size() - n : 0; i < lines.size(); ++i)
    out += (out.empty() ? "" : " | ") + lines[i];
  return out;
}

// Runs the points `todo` (indices into s.points) with at most `jobs` at a time.
// Returns 0 if every point finished (done/jammed/diverged), 1 if some failed, 128+sig if
// interrupted.
int run_pool(const Spec& s, const std::vector<size_t>& todo, int jobs, int threads, bool quiet,
             int tty_opt) {
  const std::string exe = self_exe();
  std::deque<size_t> queue(todo.begin(), todo.end());
  std::vector<Child> running;
  std::map<size_t, std::chrono::steady_clock::time_point> busy_since;  // locked by others
  int n_done = 0, n_failed = 0, n_jammed = 0;
  for (size_t i = 0; i < s.points.size(); ++i)
    if (std::find(todo.begin(), todo.end(), i) == todo.end()) {
      Status st = read_status_file(pdir(s, s.points[i]) + "/status.toml");
      n_done += st.state == "done";
      n_jammed += st.state == "jammed" || st.state == "diverged";
    }
  std::vector<double> finished_rates;  // s/strain of points finished in this invocation
  const bool tty = tty_opt < 0 ? ::isatty(2) != 0 : tty_opt != 0;
  auto t_start = std::chrono::steady_clock::now();
  auto last_print = t_start - std::chrono::hours(1);
  bool line_open = false;
  int forwarded = 0;

  struct sigaction sa {}, old_int {}, old_term {};
  sa.sa_handler = on_sweep_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  g_sweep_signal = 0;

  auto say = [&](const std::string& m) {
    if (quiet) return;
    if (line_open) { std::fprintf(stderr, "\r\033[K"); line_open = false; }
    std::fprintf(stderr, "%s\n", m.c_str());
    std::fflush(stderr);
  };
  auto lock_fds = [&]() {
    std::vector<int> v;
    for (auto& c : running) v.push_back(c.lock_fd);
    return v;
  };

  auto start_point = [&](size_t i, int lock_fd) -> bool {
    const Point& p = s.points[i];
    const std::string d = pdir(s, p);
    Status st;
    Need need = point_need(s, p, st);
    if (need == Need::Nothing) { ::close(lock_fd); return false; }
    Child c;
    c.point = i;
    c.lock_fd = lock_fd;
    c.t0 = std::chrono::steady_clock::now();
    std::vector<int> others = lock_fds();
    if (need == Need::Analyze) {
      c.phase = Child::Analyze;
      append_log(d + "/log.txt", "== lfdem sweep " + now_iso() + ": analyze (strain >= " + format_real(s.from_strain) + ")");
      c.pid = spawn({exe, "analyze", "traj.h5", "-o", "analysis.h5", "--from-strain", format_real(s.from_strain)},
                    d, d + "/log.txt", d + "/analysis.txt", threads, others);
    } else {
      std::vector<std::string> args = {exe, "run"};
      if (need == Need::Continue) {
        args.insert(args.end(), {"--restart", "traj.ckpt.h5", "-o", "traj.h5", "--checkpoint", "traj.ckpt.h5",
                                 "--strain", format_real(s.strain)});
        c.continued = true;
      } else {
        args.insert(args.end(), {"scene.toml", "-o", "traj.h5", "--checkpoint", "traj.ckpt.h5", "--force"});
      }
      args.insert(args.end(), {"--status-file", "progress.toml", "--progress-lines"});
      Progress_ pr = read_progress(d + "/progress.toml");
      c.strain_at_start = need == Need::Continue && pr.ok ? pr.strain : 0.0;
      c.progress_mtime = mtime_ns(d + "/progress.toml");
      append_log(d + "/log.txt", "== lfdem sweep " + now_iso() + ": " +
                                     (need == Need::Continue ? "continue from the checkpoint" : "start") +
                                     " (" + std::to_string(threads) + " thread" + (threads == 1 ? "" : "s") + ")");
      Status rs = st;
      rs.state = "running";
      rs.target = s.strain;
      rs.host = hostname();
      rs.message = "";
      write_status_file(d + "/status.toml", rs);
      c.pid = spawn(args, d, d + "/log.txt", "", threads, others);
    }
    running.push_back(c);
    return true;
  };

  auto finish = [&](Child& c, int wstatus) {
    const Point& p = s.points[c.point];
    const std::string d = pdir(s, p);
    Status st = read_status_file(d + "/status.toml");
    int rc = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : 128 + WTERMSIG(wstatus);
    double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - c.t0).count();
    if (c.phase == Child::Analyze) {
      if (rc == 130 || rc == 143) {  // interrupted: analysed again next time
        say("sweep: " + p.name + ": analysis interrupted");
        return;
      }
      st.analysis = rc == 0 ? "ok" : "failed";
      if (rc != 0) st.message = "analysis failed (rc " + std::to_string(rc) + "): " + last_lines(d + "/log.txt", 2);
      write_status_file(d + "/status.toml", st);
      say("sweep: " + p.name + ": analysis " + (rc == 0 ? "done" : "FAILED: " + st.message));
      if (rc != 0) ++n_failed; else ++n_done;
      return;
    }
    Progress_ pr = read_progress(d + "/progress.toml");
    // a run that failed before its first status write left the previous run's file: its
    // state ("interrupted", say) is not this run's outcome
    if (pr.ok && mtime_ns(d + "/progress.toml") == c.progress_mtime) pr.ok = false;
    st.rc = rc;
    st.target = s.strain;
    if (pr.ok) st.strain = pr.strain;
    st.wall_s += el;
    double ds = pr.ok ? pr.strain - c.strain_at_start : 0;
    bool need_analysis = false;
    if (rc == 0 && pr.ok && pr.state == "done") {
      st.state = "done";
      st.s_per_strain = st.strain > 0 ? st.wall_s / st.strain : 0;
      if (ds > 0) finished_rates.push_back(el / ds);
      need_analysis = st.strain > s.from_strain;
      st.analysis = "none";
      st.message = "";
    } else if (rc == 3 && pr.ok && (pr.state == "jammed" || pr.state == "diverged")) {
      st.state = pr.state;
      st.message = last_lines(d + "/log.txt", 2);
      st.s_per_strain = st.strain > 0 ? st.wall_s / st.strain : 0;
      ++n_jammed;
    } else if (rc == 130 || rc == 143 || (pr.ok && pr.state == "interrupted")) {
      st.state = "interrupted";
      st.message = "interrupted at strain " + format_real(st.strain) + "; continues from its checkpoint";
    } else {
      st.state = "failed";
      st.message = "lfdem run exited with status " + std::to_string(rc) + ": " + last_lines(d + "/log.txt", 3);
      ++n_failed;
    }
    write_status_file(d + "/status.toml", st);
    if (st.state == "done" || st.state == "jammed" || st.state == "diverged" || st.state == "failed") {
      char b[512];
      std::snprintf(b, sizeof b, "sweep: %s: %s at strain %.4g (%s wall, %.3g s/strain)%s%s", p.name.c_str(),
                    st.state.c_str(), st.strain, format_duration(el).c_str(), st.s_per_strain,
                    st.message.empty() ? "" : ": ", st.message.c_str());
      say(b);
    }
    if (need_analysis && !g_sweep_signal) {
      // analysis of the same point, keeping the lock
      Child a;
      a.point = c.point;
      a.lock_fd = c.lock_fd;
      a.phase = Child::Analyze;
      a.t0 = std::chrono::steady_clock::now();
      c.lock_fd = -1;
      std::vector<int> others = lock_fds();
      append_log(d + "/log.txt", "== lfdem sweep " + now_iso() + ": analyze (strain >= " + format_real(s.from_strain) + ")");
      a.pid = spawn({exe, "analyze", "traj.h5", "-o", "analysis.h5", "--from-strain", format_real(s.from_strain)}, d,
                    d + "/log.txt", d + "/analysis.txt", threads, others);
      running.push_back(a);
    } else if (st.state == "done") {
      ++n_done;
    }
  };

  auto print_progress = [&](bool force) {
    if (quiet) return;
    auto now = std::chrono::steady_clock::now();
    double since = std::chrono::duration<double>(now - last_print).count();
    if (!force && since < (tty ? 1.0 : 60.0)) return;
    last_print = now;
    // per running point: strain and recent rate
    double remaining = 0, rate_sum = 0;
    int rate_n = 0;
    std::string cur;
    for (auto& c : running) {
      const Point& p = s.points[c.point];
      if (c.phase == Child::Analyze) { cur += " " + p.name + ":analysis"; continue; }
      Progress_ pr = read_progress(pdir(s, p) + "/progress.toml");
      double strain = pr.ok ? pr.strain : c.strain_at_start;
      double t = std::chrono::duration<double>(now - c.t0).count();
      c.samples.push_back({t, strain});
      while (c.samples.size() > 2 && c.samples.front().first < t - 300) c.samples.pop_front();
      if (c.samples.size() >= 2) {
        double dt = c.samples.back().first - c.samples.front().first;
        double dg = c.samples.back().second - c.samples.front().second;
        if (dt > 5 && dg > 0) { rate_sum += dt / dg; ++rate_n; }
      }
      remaining += std::max(0.0, s.strain - strain);
      char b[128];
      std::snprintf(b, sizeof b, " %s:%.3g", p.name.c_str(), strain);
      cur += b;
    }
    for (size_t i : queue) {
      Progress_ pr = read_progress(pdir(s, s.points[i]) + "/progress.toml");
      remaining += std::max(0.0, s.strain - (pr.ok ? pr.strain : 0.0));
    }
    double spg = rate_n ? rate_sum / rate_n : NAN;
    if (!std::isfinite(spg) && !finished_rates.empty()) {
      spg = 0;
      for (double r : finished_rates) spg += r;
      spg /= finished_rates.size();
    }
    int par = std::max(1, std::min<int>(jobs, (int)(running.size() + queue.size())));
    double eta = std::isfinite(spg) ? remaining * spg / par : NAN;
    char b[512];
    std::snprintf(b, sizeof b, "sweep: %d/%zu done, %zu running, %zu queued%s%s | ETA %s (%s s/strain per job)%s",
                  n_done + n_jammed, s.points.size(), running.size(), queue.size(),
                  n_failed ? (", " + std::to_string(n_failed) + " failed").c_str() : "",
                  busy_since.empty() ? "" : (", " + std::to_string(busy_since.size()) + " run elsewhere").c_str(),
                  std::isfinite(eta) ? format_duration(eta).c_str() : "?",
                  std::isfinite(spg) ? std::to_string((long)std::lround(spg)).c_str() : "?", cur.c_str());
    std::string line = b;
    if (tty) {
      if (line.size() > 200) line = line.substr(0, 197) + "...";
      std::fprintf(stderr, "\r\033[K%s", line.c_str());
      line_open = true;
    } else {
      std::fprintf(stderr, "%s\n", line.c_str());
    }
    std::fflush(stderr);
  };

  say("sweep: " + std::to_string(todo.size()) + " of " + std::to_string(s.points.size()) +
      " state points to run in " + s.dir + " (" + std::to_string(jobs) + " at a time, " +
      std::to_string(threads) + " thread" + (threads == 1 ? "" : "s") + " each)");
  while (true) {
    // reap
    for (size_t k = 0; k < running.size();) {
      int ws = 0;
      pid_t r = ::waitpid(running[k].pid, &ws, WNOHANG);
      if (r == running[k].pid) {
        Child c = running[k];
        running.erase(running.begin() + (long)k);
        finish(c, ws);
        if (c.lock_fd >= 0) ::close(c.lock_fd);
        write_manifest(s);
        print_progress(true);
      } else {
        ++k;
      }
    }
    if (g_sweep_signal) {
      if (!forwarded) {
        forwarded = g_sweep_signal;
        say(std::string("sweep: ") + (forwarded == SIGINT ? "SIGINT" : "SIGTERM") +
            ": checkpointing every running point ...");
        for (auto& c : running) ::kill(c.pid, forwarded);
      }
      queue.clear();
      busy_since.clear();
      if (running.empty()) break;
    } else {
      // start
      for (auto it = busy_since.begin(); it != busy_since.end();) {
        if (std::chrono::steady_clock::now() - it->second > std::chrono::seconds(5)) {
          queue.push_back(it->first);
          it = busy_since.erase(it);
        } else ++it;
      }
      size_t tries = queue.size();
      while ((int)running.size() < jobs && !queue.empty() && tries-- > 0) {
        size_t i = queue.front();
        queue.pop_front();
        int fd = try_lock_point(pdir(s, s.points[i]));
        if (fd < 0) {
          if (!busy_since.count(i))
            say("sweep: " + s.points[i].name + " is being run by " + lock_holder(pdir(s, s.points[i])) +
                "; waiting for it");
          busy_since[i] = std::chrono::steady_clock::now();
          continue;
        }
        ::fcntl(fd, F_SETFD, 0);  // inherited by the point's processes
        if (!start_point(i, fd)) {
          Status st = read_status_file(pdir(s, s.points[i]) + "/status.toml");
          if (st.state == "done") ++n_done; else ++n_jammed;
        }
      }
      if (running.empty() && queue.empty() && busy_since.empty()) break;
    }
    print_progress(false);
    ::usleep(200000);
  }
  if (line_open) std::fprintf(stderr, "\n");
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  write_manifest(s);
  double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  if (forwarded) {
    say("sweep: interrupted after " + format_duration(wall) + "; every running point wrote its "
        "checkpoint. Continue with: lfdem sweep " + s.file + " -d " + s.dir);
    return 128 + forwarded;
  }
  say("sweep: finished in " + format_duration(wall) + ": " + std::to_string(n_done) + " done, " +
      std::to_string(n_jammed) + " jammed/diverged, " + std::to_string(n_failed) + " failed (" +
      s.dir + "/manifest.toml); tabulate with: lfdem sweep collect " + s.dir);
  return n_failed ? 1 : 0;
}

// ----------------------------------------------------------------------------- Slurm
std::string shell_quote(const std::string& s) {
  std::string o = "'";
  for (char c : s) {
    if (c == '\'') o += "'\\''";
    else o += c;
  }
  return o + "'";
}

int slurm(const Spec& s, const std::vector<size_t>& todo, int threads, bool submit, SlurmOpts o) {
  make_dirs(s.dir + "/slurm");
  const std::string script = s.dir + "/slurm/sweep.sbatch";
  if (todo.empty()) {
    std::cerr << "sweep: every state point of " << s.dir << " is finished; nothing to submit\n";
    return 0;
  }
  std::string jobname = s.dir.substr(s.dir.find_last_of('/') + 1);
  std::ostringstream b;
  b << "#!/bin/bash\n"
    << "#SBATCH --job-name=lfdem-" << jobname << "\n"
    << "#SBATCH --array=0-" << (todo.size() - 1);
  if (o.max_running > 0) b << "%" << o.max_running;
  b << "\n#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=" << threads << "\n";
  if (!o.time.empty()) b << "#SBATCH --time=" << o.time << "\n";
  if (!o.partition.empty()) b << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.account.empty()) b << "#SBATCH --account=" << o.account << "\n";
  b << "#SBATCH --requeue\n#SBATCH --open-mode=append\n"
    << "#SBATCH --signal=B:TERM@120\n"
    << "#SBATCH --output=" << s.dir << "/slurm/%x_%A_%a.out\n";
  for (auto& e : o.extra) b << e << "\n";
  b << "# Written by `lfdem sweep " << s.file << " --slurm` at " << now_iso() << ".\n"
    << "# One array task per state point that was unfinished then. Each task runs the point with\n"
    << "# `lfdem sweep --point NAME`, which continues from the point's checkpoint if it has one, so\n"
    << "# a requeued task resumes. 120 s before the time limit the task is sent SIGTERM: the point\n"
    << "# writes its checkpoint and the task requeues itself.\n"
    << "set -u\n";
  for (auto& m : o.modules) b << "module load " << m << "\n";
  b << "POINTS=(";
  for (size_t i : todo) b << " " << shell_quote(s.points[i].name);
  b << " )\n"
    << "export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-" << threads << "}\n"
    << "export OMP_PROC_BIND=${OMP_PROC_BIND:-false}\n"
    << shell_quote(self_exe()) << " sweep " << shell_quote(absolute(s.file)) << " -d " << shell_quote(s.dir)
    << " --threads \"$OMP_NUM_THREADS\" --point \"${POINTS[$SLURM_ARRAY_TASK_ID]}\" &\n"
    << "pid=$!\n"
    << "trap 'kill -TERM $pid 2>/dev/null' TERM INT\n"
    << "wait $pid; rc=$?\n"
    << "while kill -0 $pid 2>/dev/null; do wait $pid; rc=$?; done\n"
    << "if [ $rc -eq 143 ] || [ $rc -eq 130 ]; then\n"
    << "  echo \"lfdem sweep: point ${POINTS[$SLURM_ARRAY_TASK_ID]} interrupted; requeueing it to continue from its checkpoint\"\n"
    << "  scontrol requeue \"${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}\" || true\n"
    << "fi\n"
    << "exit $rc\n";
  write_atomic(script, b.str());
  ::chmod(script.c_str(), 0755);
  std::cerr << "sweep: wrote " << script << " (" << todo.size() << " array tasks";
  if (o.max_running > 0) std::cerr << ", at most " << o.max_running << " at a time";
  std::cerr << ", " << threads << " CPU" << (threads == 1 ? "" : "s") << " each)\n";
  if (!submit) {
    std::cout << script << "\n";
    std::cerr << "  submit with: sbatch " << script << "   (or lfdem sweep ... --slurm --submit)\n";
    return 0;
  }
  std::string cmd = "sbatch " + shell_quote(script) + " 2>&1";
  FILE* f = ::popen(cmd.c_str(), "r");
  if (!f) throw InputError("cannot run sbatch: " + std::string(std::strerror(errno)));
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, f)) out += buf;
  int st = ::pclose(f);
  int rc = WIFEXITED(st) ? WEXITSTATUS(st) : 1;
  if (rc == 127)
    throw InputError("sbatch not found on PATH: is this a Slurm login node? The script is " + script);
  if (rc != 0) throw InputError("sbatch failed (status " + std::to_string(rc) + "): " + out);
  std::cout << out;
  std::cout.flush();
  return 0;
}

// ----------------------------------------------------------------------------- status
// Reads only: no manifest, no lock file written (a folder on a read-only mount can be inspected).
int print_status(const Spec& s) {
  int n_fin = 0;
  for (const auto& p : s.points) {
    Status st = read_status_file(pdir(s, p) + "/status.toml");
    Progress_ pr = read_progress(pdir(s, p) + "/progress.toml");
    std::string state = st.state;
    const bool active = point_locked(pdir(s, p));
    if (state == "running" && !active) state = "interrupted";
    if (active) state = "running";
    double strain = std::max(st.strain, pr.ok ? pr.strain : 0.0);
    n_fin += finished_state(state) && (state != "done" || strain >= s.strain - 1e-9);
    std::printf("%-36s %-12s strain %8.4g / %-6g wall %9s  %s\n", p.name.c_str(), state.c_str(), strain,
                s.strain, st.wall_s > 0 ? format_duration(st.wall_s).c_str() : "-", st.message.c_str());
  }
  std::printf("%d of %zu state points finished (%s)\n", n_fin, s.points.size(), s.dir.c_str());
  return 0;
}

}  // namespace

std::string sweep_help() {
  return R"(usage: lfdem sweep SWEEP.toml [-d DIR] [-j JOBS] [--threads T] [-q] [--progress-lines]
       lfdem sweep SWEEP.toml [-d DIR] --slurm [--submit] [--partition P] [--account A]
                              [--time HH:MM:SS] [--max-running M] [--threads T]
       lfdem sweep SWEEP.toml [-d DIR] --point NAME|INDEX [--threads T]
       lfdem sweep SWEEP.toml [-d DIR] --status | --list
       lfdem sweep collect DIR [--from-strain G] [--seed S]

Runs a grid of state points from one base scene (see the sweep file format below), each in
DIR/points/NAME/ (scene.toml, traj.h5, traj.ckpt.h5, analysis.h5, log.txt, status.toml).

  (no mode)       run every unfinished point locally, JOBS at a time with T threads each
                  (defaults: T = [slurm] threads or 1, JOBS = cores / T). Resumable: finished
                  points are skipped, interrupted ones continue from their checkpoint, bitwise
                  as if never stopped. Ctrl-C (SIGINT) or SIGTERM checkpoints every running point
                  and exits with 130 / 143. A folder made from another base scene is refused.
  --slurm         write DIR/slurm/sweep.sbatch: a job array, one task per unfinished point
                  (%M concurrency with --max-running, --requeue; a requeued or timed-out task
                  continues from its checkpoint); prints its path. --submit also runs sbatch
                  and prints its "Submitted batch job ID" line.
  --point P       run one point (by name or index) in this process's slot: what an array task
                  runs. Waits if another process holds the point.
  --status        one line per point (state, strain, wall time); reads only (writes nothing,
                  so it is safe beside a running sweep, also one of another lfdem version)
  --list          the points' names and values, without touching DIR
  collect DIR     sweep.csv + sweep.h5 (+ sweep_lines.csv): one row per state point (phi,
                  sigma, window, eta_r and <gammadot> with block errors, stationarity test, Z,
                  Z_net, every m_rig reading with its std and chi_rig with a bootstrap error,
                  N_C, f_perc, r0, std and kurtosis of omega~, near-contact C_omega) and the
                  state-diagram lines per stress: phi_J (Maron-Pierce, with error), DST onset,
                  phi_c (chi_rig peak with error, or "no peak in range"). Works on a partial
                  sweep (unfinished points are listed with their state).

Sweep file:
  base = "scene.toml"               # or [base.system] ... inline; default: the embedded scene
  dir = "folder"                    # default: the sweep file's name without .toml
  replicas = 3                      # optional: seeds s, s+1, s+2 of the base as last axis
  [set]                             # fixed overrides, e.g. "conventions.lfdem_compat" = true
  [axes]                            # any scene keys; every combination, first axis outermost
  "system.phi" = [0.72, 0.74, 0.76]
  "control.value" = [10.0, 100.0]
  [run]
  strain = 4.0                      # required
  [analysis]
  from_strain = 2.0                 # steady-state window start (default 2, as the paper)
  [slurm]                           # partition, account, time, max_running, threads,
                                    # modules = [...] (module load), extra = ["#SBATCH ..."]
Exit status: 0 all finished (done or jammed), 1 a point failed, 2 bad input, 128+signal.
)";
}

int sweep_main(int argc, char** argv) {
  try {
    if (argc >= 2 && std::string(argv[1]) == "collect") return sweep_collect_main(argc - 1, argv + 1);
    std::string file, dir, point, partition, account, time_limit;
    int jobs = 0, threads = 0, max_running = -1, tty = -1;
    bool do_slurm = false, submit = false, status = false, list = false, quiet = false;
    for (int i = 1; i < argc; ++i) {
      std::string a = argv[i];
      auto need = [&]() -> std::string {
        if (i + 1 >= argc) throw InputError("lfdem sweep: " + a + " needs a value");
        return argv[++i];
      };
      auto need_int = [&](int lo) {
        std::string v = need();
        char* e = nullptr;
        long x = std::strtol(v.c_str(), &e, 10);
        if (e == v.c_str() || *e || x < lo)
          throw InputError("lfdem sweep: " + a + " needs an integer >= " + std::to_string(lo) + ", got '" + v + "'");
        return (int)x;
      };
      if (a == "-h" || a == "--help") { std::cout << sweep_help(); return 0; }
      else if (a == "-d" || a == "--dir") dir = need();
      else if (a == "-j" || a == "--jobs") jobs = need_int(1);
      else if (a == "--threads") threads = need_int(1);
      else if (a == "--slurm") do_slurm = true;
      else if (a == "--submit") submit = true;
      else if (a == "--partition") partition = need();
      else if (a == "--account") account = need();
      else if (a == "--time") time_limit = need();
      else if (a == "--max-running") max_running = need_int(0);
      else if (a == "--point") point = need();
      else if (a == "--status") status = true;
      else if (a == "--list") list = true;
      else if (a == "-q" || a == "--quiet") quiet = true;
      else if (a == "--progress-lines") tty = 0;
      else if (!a.empty() && a[0] == '-') throw InputError("lfdem sweep: unknown option " + a + " (see lfdem sweep --help)");
      else if (file.empty()) file = a;
      else throw InputError("lfdem sweep: more than one sweep file given ('" + file + "', '" + a + "')");
    }
    if (file.empty()) { std::cerr << sweep_help(); return 2; }
    if (submit && !do_slurm) throw InputError("lfdem sweep: --submit goes with --slurm");
    Spec s = read_spec(file, dir);
    if (list) {
      for (const auto& p : s.points) {
        std::printf("%d %s", p.index, p.name.c_str());
        for (auto& [k, v] : p.values) std::printf(" %s=%s", k.c_str(), v.c_str());
        std::printf("\n");
      }
      return 0;
    }
    if (threads == 0) threads = s.threads;
    prepare_folder(s, !status);
    if (status) return print_status(s);
    std::vector<size_t> todo;
    if (!point.empty()) {
      size_t found = s.points.size();
      for (size_t i = 0; i < s.points.size(); ++i)
        if (s.points[i].name == point || std::to_string(s.points[i].index) == point) found = i;
      if (found == s.points.size())
        throw InputError("lfdem sweep: no state point '" + point + "' in " + file + " (lfdem sweep " + file + " --list)");
      todo.push_back(found);
      return run_pool(s, todo, 1, threads, quiet, 0);
    }
    for (size_t i = 0; i < s.points.size(); ++i) {
      Status st;
      if (point_need(s, s.points[i], st) != Need::Nothing) todo.push_back(i);
    }
    write_manifest(s);
    if (do_slurm) {
      SlurmOpts o = s.slurm;
      if (!partition.empty()) o.partition = partition;
      if (!account.empty()) o.account = account;
      if (!time_limit.empty()) o.time = time_limit;
      if (max_running >= 0) o.max_running = max_running;
      return slurm(s, todo, threads, submit, o);
    }
    if (jobs == 0) {
      long nc = ::sysconf(_SC_NPROCESSORS_ONLN);
      jobs = std::max(1, (int)(nc > 0 ? nc : 1) / threads);
    }
    if (todo.empty()) {
      if (!quiet)
        std::cerr << "sweep: every state point of " << s.dir << " is finished (" << s.points.size()
                  << " points); tabulate with: lfdem sweep collect " << s.dir << "\n";
      return 0;
    }
    return run_pool(s, todo, jobs, threads, quiet, tty);
  } catch (const InputError& e) {
    std::cerr << "lfdem sweep: error: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace lfdem
