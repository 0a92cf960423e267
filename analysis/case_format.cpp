#include "analysis/case_format.hpp"

#include <algorithm>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <stdexcept>

#include "analysis/json.hpp"

namespace lfdem::analysis {

namespace {
[[noreturn]] void fail(const std::string& name, int line, const std::string& msg) {
  throw std::runtime_error(name + ":" + std::to_string(line) + ": " + msg);
}
long long to_ll(const std::string& s, const std::string& name, int line) {
  size_t p = 0;
  long long v = 0;
  try { v = std::stoll(s, &p); } catch (...) { p = 0; }
  if (p != s.size()) fail(name, line, "expected an integer, got '" + s + "'");
  return v;
}
double to_d(const std::string& s, const std::string& name, int line) {
  size_t p = 0;
  double v = 0;
  try { v = std::stod(s, &p); } catch (...) { p = 0; }
  if (p != s.size()) fail(name, line, "expected a number, got '" + s + "'");
  return v;
}
}  // namespace

RigidityCase read_rigidity_case(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open network file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_rigidity_case(ss.str(), path);
}

RigidityCase parse_rigidity_case(const std::string& text, const std::string& name) {
  RigidityCase c;
  c.path = name;
  std::istringstream in(text);
  std::string line;
  int ln = 0;
  long long declaredM = -1;
  bool haveN = false;
  double Lx = 0, Ly = 0, delta = 0;
  std::vector<double> x, y, r;
  std::vector<char> hasX;
  while (std::getline(in, line)) {
    ++ln;
    std::istringstream ls(line);
    std::vector<std::string> tok;
    std::string t;
    while (ls >> t) tok.push_back(t);
    if (tok.empty() || tok[0][0] == '#') continue;
    const std::string& rec = tok[0];
    if (rec == "N") {
      if (tok.size() != 2) fail(name, ln, "N takes one value");
      long long n = to_ll(tok[1], name, ln);
      if (n < 0 || n > 100000000) fail(name, ln, "bad particle count");
      c.net.N = (int)n;
      haveN = true;
      x.assign(n, 0); y.assign(n, 0); r.assign(n, 0); hasX.assign(n, 0);
    } else if (rec == "M") {
      if (tok.size() != 2) fail(name, ln, "M takes one value");
      declaredM = to_ll(tok[1], name, ln);
    } else if (rec == "C") {
      if (!haveN) fail(name, ln, "C before N");
      if (tok.size() != 4) fail(name, ln, "C takes i j t");
      long long i = to_ll(tok[1], name, ln), j = to_ll(tok[2], name, ln), tt = to_ll(tok[3], name, ln);
      if (i < 0 || j < 0 || i >= c.net.N || j >= c.net.N || i == j)
        fail(name, ln, "contact particle index out of range or self contact");
      if (tt != 1 && tt != 2) fail(name, ln, "contact type must be 1 (sliding) or 2 (non-sliding)");
      c.net.ci.push_back((int)i);
      c.net.cj.push_back((int)j);
      c.net.ncons.push_back((int)tt);
    } else if (rec == "BOX") {
      if (tok.size() != 4) fail(name, ln, "BOX takes Lx Ly delta");
      Lx = to_d(tok[1], name, ln);
      Ly = to_d(tok[2], name, ln);
      delta = to_d(tok[3], name, ln);
      if (!(Lx > 0 && Ly > 0)) fail(name, ln, "BOX sides must be positive");
      c.has_box = true;
    } else if (rec == "X") {
      if (!haveN) fail(name, ln, "X before N");
      if (tok.size() != 5) fail(name, ln, "X takes i x y r");
      long long i = to_ll(tok[1], name, ln);
      if (i < 0 || i >= c.net.N) fail(name, ln, "X particle index out of range");
      x[i] = to_d(tok[2], name, ln);
      y[i] = to_d(tok[3], name, ln);
      r[i] = to_d(tok[4], name, ln);
      hasX[i] = 1;
    } else if (rec == "EXP") {
      if (tok.size() < 2) fail(name, ln, "EXP needs a key");
      c.exp.emplace_back(tok[1], std::vector<std::string>(tok.begin() + 2, tok.end()));
    } else if (rec == "KNB") {
      if (tok.size() < 3) fail(name, ln, "KNB needs k and a key");
      int k = (int)to_ll(tok[1], name, ln);
      c.knb[k].emplace_back(tok[2], std::vector<std::string>(tok.begin() + 3, tok.end()));
    } else if (rec == "VERIFIED") {
      continue;
    } else {
      fail(name, ln, "unknown record '" + rec + "'");
    }
  }
  if (!haveN) throw std::runtime_error(name + ": no 'N' line (not a network file?)");
  if (declaredM >= 0 && declaredM != (long long)c.net.ci.size())
    throw std::runtime_error(name + ": M says " + std::to_string(declaredM) + " contacts but " +
                             std::to_string(c.net.ci.size()) + " C lines follow");
  {
    std::set<std::pair<int, int>> seen;
    for (size_t m = 0; m < c.net.ci.size(); ++m) {
      auto key = std::minmax(c.net.ci[m], c.net.cj[m]);
      if (!seen.insert(key).second)
        throw std::runtime_error(name + ": two contacts between particles " + std::to_string(key.first) +
                                 " and " + std::to_string(key.second));
    }
  }
  bool allX = c.net.N > 0 && std::all_of(hasX.begin(), hasX.end(), [](char v) { return v != 0; });
  c.net.lattice = Lattice::box2d(c.has_box ? Lx : 1, c.has_box ? Ly : 1, delta);
  if (c.has_box && allX) {
    c.net.has_geometry = true;
    c.net.pos.resize(2 * (size_t)c.net.N);
    for (int i = 0; i < c.net.N; ++i) { c.net.pos[2 * i] = x[i]; c.net.pos[2 * i + 1] = y[i]; }
    c.net.radius = r;
    case_shifts(c.net);
  } else if (c.has_box && c.net.N > 0) {
    throw std::runtime_error(name + ": BOX given but not every particle has an X line");
  }
  return c;
}

const RigidityReport::Item* RigidityReport::find(const std::string& key) const {
  for (const auto& it : exp)
    if (it.key == key) return &it;
  return nullptr;
}
const RigidityReport::Item* RigidityReport::find(int k, const std::string& key) const {
  auto f = knb.find(k);
  if (f == knb.end()) return nullptr;
  for (const auto& it : f->second)
    if (it.key == key) return &it;
  return nullptr;
}

RigidityReport rigidity_report(const Network& net, const std::vector<int>& ks) {
  RigidityReport rep;
  RigidityAnalysis ra = analyze_rigidity(net, true);
  const auto& pg = ra.pg;
  auto add = [&](const std::string& k, std::vector<long long> v) { rep.exp.push_back({k, std::move(v)}); };
  auto vec = [](const auto& src) { return std::vector<long long>(src.begin(), src.end()); };
  add("rank", {pg.rank});
  add("redundant", {pg.redundant});
  add("dof", {pg.dof});
  add("n_conn", {pg.n_conn});
  add("floppy_internal", {pg.floppy_internal});
  add("n_clusters", {pg.n_clusters});
  {
    auto s = vec(pg.cluster_size);
    std::sort(s.begin(), s.end(), std::greater<long long>());
    add("cluster_sizes", s);
  }
  add("n_member", {ra.n_member});
  add("n_interior", {ra.n_interior});
  add("n_allnbr_rigid", {ra.n_allnbr_rigid});
  add("n_isolated_member", {ra.n_isolated_member});
  add("n_overcon_contacts", {pg.n_overcon_contacts});
  add("particle_label", vec(pg.particle_label));
  add("contact_label", vec(pg.contact_label));
  add("contact_overcon", vec(pg.contact_overcon));
  add("particle_interior", vec(ra.particle_interior));
  add("particle_allnbr_rigid", vec(ra.particle_allnbr_rigid));
  add("cluster_isolated", vec(ra.cluster_isolated));
  if (ra.has_wrap) add("cluster_wrap_rank", vec(ra.cluster_wrap_rank));
  for (int k : ks) {
    KClusters kc = k_neighbour_clusters(net, k, true);
    auto& L = rep.knb[k];
    L.push_back({"n_kparticles", {kc.n_kparticles}});
    L.push_back({"n_kclusters", {kc.n_kclusters}});
    L.push_back({"kcluster_sizes", vec(kc.sizes)});
    L.push_back({"particle_klabel", vec(kc.label)});
    if (kc.has_wrap) {
      std::vector<long long> wr, es;
      for (const auto& w : kc.winding) { wr.push_back(w.rank); es.push_back(w.extent_spanning); }
      L.push_back({"kcluster_wrap_rank", wr});
      L.push_back({"kcluster_extent_spanning", es});
      L.push_back({"percolating", {kc.percolating ? 1 : 0}});
      auto& W = rep.windings[k];
      for (int c = 0; c < kc.n_kclusters; ++c)
        if (kc.winding[c].rank > 0) W.push_back({c, kc.winding[c].basis});
    }
  }
  return rep;
}

std::string report_text(const RigidityReport& r) {
  std::ostringstream os;
  for (const auto& it : r.exp) {
    os << "EXP " << it.key;
    for (long long v : it.v) os << ' ' << v;
    os << '\n';
  }
  for (const auto& [k, L] : r.knb) {
    for (const auto& it : L) {
      os << "KNB " << k << ' ' << it.key;
      for (long long v : it.v) os << ' ' << v;
      os << '\n';
    }
    auto w = r.windings.find(k);
    if (w != r.windings.end())
      for (const auto& cw : w->second) {
        os << "KNB " << k << " winding " << cw.cid;
        for (const auto& row : cw.basis) os << ' ' << row[0] << ' ' << row[1];
        os << '\n';
      }
  }
  return os.str();
}

std::string report_json(const RigidityReport& r) {
  JsonWriter j;
  auto item = [&](const RigidityReport::Item& it) {
    j.key(it.key);
    if (it.v.size() == 1 && it.key.rfind("particle_", 0) != 0 && it.key.rfind("contact_", 0) != 0 &&
        it.key.rfind("cluster_", 0) != 0 && it.key.rfind("kcluster_", 0) != 0)
      j.value(it.v[0]);
    else
      j.array(it.v);
  };
  j.begin_object();
  for (const auto& it : r.exp) item(it);
  j.key("knb").begin_object();
  for (const auto& [k, L] : r.knb) {
    j.key(std::to_string(k)).begin_object();
    for (const auto& it : L) item(it);
    auto w = r.windings.find(k);
    if (w != r.windings.end()) {
      j.key("winding").begin_array();
      for (const auto& cw : w->second) {
        j.begin_object().key("cluster").value(cw.cid).key("basis").begin_array();
        for (const auto& row : cw.basis) {
          j.begin_array().value(row[0]).value(row[1]).end_array();
        }
        j.end_array().end_object();
      }
      j.end_array();
    }
    j.end_object();
  }
  j.end_object();
  j.end_object();
  return j.str() + "\n";
}

namespace {
// Builds expected-id -> our-id map from two label vectors; returns false if not a bijection
// with -1 <-> -1.
bool label_map(const std::vector<long long>& expv, const std::vector<long long>& ours,
               std::map<long long, long long>& m, std::string& why) {
  if (expv.size() != ours.size()) { why = "length " + std::to_string(ours.size()) + " vs expected " + std::to_string(expv.size()); return false; }
  std::map<long long, long long> inv;
  for (size_t i = 0; i < expv.size(); ++i) {
    long long e = expv[i], o = ours[i];
    if ((e < 0) != (o < 0)) { why = "entry " + std::to_string(i) + ": " + std::to_string(o) + " vs expected " + std::to_string(e); return false; }
    if (e < 0) continue;
    auto a = m.emplace(e, o);
    auto b = inv.emplace(o, e);
    if (a.first->second != o || b.first->second != e) {
      why = "entry " + std::to_string(i) + " breaks the partition (expected id " + std::to_string(e) + ", ours " + std::to_string(o) + ")";
      return false;
    }
  }
  return true;
}
std::string join(const std::vector<long long>& v) {
  std::string s;
  for (size_t i = 0; i < v.size() && i < 40; ++i) s += (i ? " " : "") + std::to_string(v[i]);
  if (v.size() > 40) s += " ...";
  return s;
}
}  // namespace

std::vector<std::string> compare_with_expected(const RigidityCase& c, const RigidityReport& r) {
  std::vector<std::string> bad;
  auto parse = [&](const std::vector<std::string>& s) {
    std::vector<long long> v;
    for (const auto& t : s) v.push_back(std::stoll(t));
    return v;
  };
  // ---- EXP
  std::map<long long, long long> cmap;
  bool have_map = false;
  for (const auto& [key, vals] : c.exp)
    if (key == "particle_label") {
      const auto* it = r.find(key);
      std::string why;
      if (!it || !label_map(parse(vals), it->v, cmap, why)) bad.push_back("EXP particle_label: " + why);
      have_map = true;
    }
  auto per_cluster = [&](const std::string& tag, const std::vector<long long>& expv,
                         const std::vector<long long>& ours, const std::map<long long, long long>& m, bool mapped) {
    if (expv.size() != ours.size()) {
      bad.push_back(tag + ": " + join(ours) + " vs expected " + join(expv));
      return;
    }
    for (size_t e = 0; e < expv.size(); ++e) {
      long long o = (long long)e;
      if (mapped) {
        auto f = m.find((long long)e);
        if (f == m.end()) { bad.push_back(tag + ": expected cluster " + std::to_string(e) + " has no members"); return; }
        o = f->second;
      }
      if (o < 0 || o >= (long long)ours.size() || ours[o] != expv[e]) {
        bad.push_back(tag + ": " + join(ours) + " vs expected " + join(expv));
        return;
      }
    }
  };
  for (const auto& [key, vals] : c.exp) {
    if (key == "particle_label") continue;
    const auto* it = r.find(key);
    if (!it) { bad.push_back("EXP " + key + ": not computed (no geometry?)"); continue; }
    auto expv = parse(vals);
    if (key == "contact_label") {
      if (expv.size() != it->v.size()) { bad.push_back("EXP contact_label: length"); continue; }
      for (size_t m = 0; m < expv.size(); ++m) {
        long long want = expv[m] < 0 ? -1 : (have_map && cmap.count(expv[m]) ? cmap[expv[m]] : expv[m]);
        if (it->v[m] != want) { bad.push_back("EXP contact_label: contact " + std::to_string(m) + ": " + std::to_string(it->v[m]) + " vs expected " + std::to_string(expv[m])); break; }
      }
    } else if (key == "cluster_isolated" || key == "cluster_wrap_rank") {
      per_cluster("EXP " + key, expv, it->v, cmap, have_map);
    } else if (expv != it->v) {
      bad.push_back("EXP " + key + ": " + join(it->v) + " vs expected " + join(expv));
    }
  }
  // ---- KNB
  for (const auto& [k, lines] : c.knb) {
    std::map<long long, long long> km;
    bool kmapped = false;
    for (const auto& [key, vals] : lines)
      if (key == "particle_klabel") {
        const auto* it = r.find(k, key);
        std::string why;
        if (!it || !label_map(parse(vals), it->v, km, why)) bad.push_back("KNB " + std::to_string(k) + " particle_klabel: " + why);
        kmapped = true;
      }
    std::set<long long> expected_wind;
    for (const auto& [key, vals] : lines) {
      std::string tag = "KNB " + std::to_string(k) + " " + key;
      if (key == "particle_klabel") continue;
      if (key == "winding") {
        auto v = parse(vals);
        if (v.size() != 3 && v.size() != 5) { bad.push_back(tag + ": malformed expected line"); continue; }
        long long cid = kmapped && km.count(v[0]) ? km[v[0]] : v[0];
        expected_wind.insert(cid);
        std::vector<IVec> eb{{v[1], v[2], 0}};
        if (v.size() == 5) eb.push_back({v[3], v[4], 0});
        const RigidityReport::Winding* ow = nullptr;
        auto wf = r.windings.find(k);
        if (wf != r.windings.end())
          for (const auto& w : wf->second)
            if (w.cid == cid) ow = &w;
        if (!ow) { bad.push_back(tag + ": cluster " + std::to_string(v[0]) + " does not wrap in ours"); continue; }
        if (!same_lattice(eb, ow->basis, 2)) {
          std::string o;
          for (const auto& row : ow->basis) o += " " + std::to_string(row[0]) + " " + std::to_string(row[1]);
          bad.push_back(tag + " " + std::to_string(v[0]) + ": lattice" + o + " vs expected " + join(std::vector<long long>(v.begin() + 1, v.end())));
        }
        continue;
      }
      const auto* it = r.find(k, key);
      if (!it) { bad.push_back(tag + ": not computed"); continue; }
      auto expv = parse(vals);
      if (key == "kcluster_sizes" || key == "kcluster_wrap_rank" || key == "kcluster_extent_spanning")
        per_cluster(tag, expv, it->v, km, kmapped);
      else if (expv != it->v)
        bad.push_back(tag + ": " + join(it->v) + " vs expected " + join(expv));
    }
    // every wrapping cluster of ours must have an expected winding line (when the case lists any)
    bool case_has_wrap = false;
    for (const auto& [key, vals] : lines) case_has_wrap |= key == "kcluster_wrap_rank";
    auto wf = r.windings.find(k);
    if (case_has_wrap && wf != r.windings.end())
      for (const auto& w : wf->second)
        if (!expected_wind.count(w.cid))
          bad.push_back("KNB " + std::to_string(k) + " winding: our cluster " + std::to_string(w.cid) + " wraps but no expected line");
  }
  return bad;
}

}  // namespace lfdem::analysis
