// HDF5 trajectories: the exact layout of docs/interfaces.md (checked with the HDF5 C API),
// reading back, refusing to overwrite, appending after a restart, corrupt and foreign files,
// and a writer killed with SIGKILL leaves a readable file.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <string>

#include "src/core/errors.hpp"
#include "src/io/h5md.hpp"
#include "src/io/observables.hpp"
#include "tests/test_io_util.hpp"
#include "tests/test_run_util.hpp"

using Catch::Matchers::ContainsSubstring;
using lfdem::HostFrame;
using lfdem::InputError;

namespace {

std::string tmp_path(const std::string& name) {
  return "/tmp/lfdem_test_io_" + std::to_string((long)::getpid()) + "_" + name;
}

// A small 2D frame with `m` contacts; values depend on t so frames differ.
HostFrame make_frame(int N, int t, int m) {
  HostFrame f;
  f.dim = 2;
  f.N = N;
  f.lx = 10;
  f.ly = 0;
  f.lz = 8;
  f.shear_disp = 0.25 * t;
  f.strain = 0.01 * t;
  f.time = 0.1 * t + 0.05;
  f.step = 10 * t;
  f.shear_rate = 1.5;
  for (int i = 0; i < N; ++i) {
    f.pos.insert(f.pos.end(), {0.5 + i + 0.001 * t, 0.0, 0.3 * i + 0.1});
    f.vel.insert(f.vel.end(), {0.1 * i - t, 0.0, -0.02 * i});
    f.omega.insert(f.omega.end(), {0.0, 0.7 + 0.01 * i * t, 0.0});
    f.radius.push_back(i % 2 ? 1.4 : 1.0);
    f.species.push_back(i % 2);
  }
  for (int k = 0; k < m; ++k) {
    f.c_p0.push_back(k);
    f.c_p1.push_back(k + 1 + t % 2);
    f.c_state.push_back(1 + k % 3);
    f.c_fn.push_back(0.5 * k + t);
    f.c_ft.insert(f.c_ft.end(), {0.1 * k, 0.0, -0.1 * t});
    f.c_image.insert(f.c_image.end(), {k % 2, 0, -(k % 2)});
  }
  f.obs.step = f.step;
  f.obs.strain = f.strain;
  f.obs.time = f.time;
  f.obs.shear_rate = f.shear_rate;
  f.obs.viscosity = 10 + t;
  f.obs.viscosity_contact = 3 + t;
  f.obs.Z = 2.5;
  f.obs.cg_iterations = 17 + t;
  f.obs.dt = 1e-4;
  f.obs.min_gap = -0.01;
  return f;
}

std::vector<hsize_t> dims(hid_t f, const char* p) { return lfdem::h5::dims_of(f, p); }

// A child process that runs body(write end of a pipe) and then exits; the parent reads the
// pipe's other end (Writer::fd) and kills the child with SIGKILL (kill_child: its wait status).
struct Writer {
  pid_t pid = -1;
  int fd = -1;
};
template <class F>
Writer fork_writer(F body) {
  int fds[2];
  REQUIRE(::pipe(fds) == 0);
  pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    ::close(fds[0]);
    try {
      body(fds[1]);
    } catch (...) {
    }
    ::_exit(0);
  }
  ::close(fds[1]);
  return {pid, fds[0]};
}
int kill_child(const Writer& w) {
  ::kill(w.pid, SIGKILL);
  int st = 0;
  ::waitpid(w.pid, &st, 0);
  ::close(w.fd);
  return st;
}

H5T_class_t tclass(hid_t f, const char* p, size_t* size) {
  hid_t d = H5Dopen2(f, p, H5P_DEFAULT);
  REQUIRE(d >= 0);
  hid_t t = H5Dget_type(d);
  H5T_class_t c = H5Tget_class(t);
  *size = H5Tget_size(t);
  H5Tclose(t);
  H5Dclose(d);
  return c;
}

void write_three(const std::string& path, const std::string& scene) {
  lfdem::TrajectoryWriter w;
  HostFrame f0 = make_frame(5, 0, 2);
  w.create(path, f0, scene, "lfdem-kokkos test", true);
  const int counts[3] = {2, 0, 3};
  for (int t = 0; t < 3; ++t) {
    HostFrame f = make_frame(5, t, counts[t]);
    w.write_observables(f.obs);
    w.write_frame(f);
  }
  HostFrame extra = make_frame(5, 3, 0);
  w.write_observables(extra.obs);  // one more observable row than frames
  w.close();
}

}  // namespace

TEST_CASE("h5md: every path, type and shape of the layout", "[io][h5md]") {
  const std::string path = tmp_path("layout.h5");
  const std::string scene = "[system]\nN = 5\n# resolved scene text\n";
  write_three(path, scene);
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  // /h5md
  hid_t g = H5Gopen2(f, "/h5md", H5P_DEFAULT);
  REQUIRE(g >= 0);
  CHECK(lfdem::h5::read_int_attr(g, "version") == std::vector<long long>{1, 1});
  H5Gclose(g);
  g = H5Gopen2(f, "/h5md/author", H5P_DEFAULT);
  CHECK_FALSE(lfdem::h5::read_string_attr(g, "name").empty());
  H5Gclose(g);
  g = H5Gopen2(f, "/h5md/creator", H5P_DEFAULT);
  CHECK(lfdem::h5::read_string_attr(g, "name") == "lfdem-kokkos");
  CHECK(lfdem::h5::read_string_attr(g, "version") == "lfdem-kokkos test");
  H5Gclose(g);
  // particles
  size_t sz = 0;
  for (const char* grp : {"position", "velocity", "angular_velocity"}) {
    std::string b = std::string("/particles/all/") + grp;
    INFO(b);
    CHECK(dims(f, (b + "/step").c_str()) == std::vector<hsize_t>{3});
    CHECK(tclass(f, (b + "/step").c_str(), &sz) == H5T_INTEGER);
    CHECK(sz == 8);
    CHECK(dims(f, (b + "/time").c_str()) == std::vector<hsize_t>{3});
    CHECK(tclass(f, (b + "/time").c_str(), &sz) == H5T_FLOAT);
    CHECK(sz == 8);
    CHECK(dims(f, (b + "/value").c_str()) == std::vector<hsize_t>{3, 5, 3});
    CHECK(tclass(f, (b + "/value").c_str(), &sz) == H5T_FLOAT);
  }
  CHECK(lfdem::h5::read_int64s(f, "/particles/all/position/step") == std::vector<long long>{0, 10, 20});
  CHECK(lfdem::h5::read_doubles(f, "/particles/all/velocity/time") == std::vector<double>{0.05, 0.1 * 1 + 0.05, 0.1 * 2 + 0.05});
  {
    auto v = lfdem::h5::read_doubles(f, "/particles/all/position/value");
    HostFrame f2 = make_frame(5, 2, 3);
    CHECK(std::vector<double>(v.begin() + 30, v.end()) == f2.pos);
  }
  CHECK(dims(f, "/particles/all/radius") == std::vector<hsize_t>{5});
  CHECK(tclass(f, "/particles/all/radius", &sz) == H5T_FLOAT);
  CHECK(dims(f, "/particles/all/species") == std::vector<hsize_t>{5});
  CHECK(tclass(f, "/particles/all/species", &sz) == H5T_INTEGER);
  CHECK(sz == 4);
  g = H5Gopen2(f, "/particles/all/box", H5P_DEFAULT);
  REQUIRE(g >= 0);
  CHECK(lfdem::h5::read_int_attr(g, "dimension") == std::vector<long long>{3});
  {
    hid_t a = H5Aopen(g, "boundary", H5P_DEFAULT);
    hid_t sp = H5Aget_space(a);
    CHECK(H5Sget_simple_extent_npoints(sp) == 3);
    hid_t t = H5Aget_type(a);
    char* s[3];
    REQUIRE(H5Aread(a, t, s) >= 0);
    for (int i = 0; i < 3; ++i) { CHECK(std::string(s[i]) == "periodic"); H5free_memory(s[i]); }
    H5Tclose(t); H5Sclose(sp); H5Aclose(a);
  }
  H5Gclose(g);
  CHECK(dims(f, "/particles/all/box/edges/step") == std::vector<hsize_t>{3});
  CHECK(dims(f, "/particles/all/box/edges/time") == std::vector<hsize_t>{3});
  CHECK(dims(f, "/particles/all/box/edges/value") == std::vector<hsize_t>{3, 3, 3});
  {
    auto e = lfdem::h5::read_doubles(f, "/particles/all/box/edges/value");
    // frame 2: rows (lx,0,0), (0,ly,0), (D_x,0,lz); 2D: ly = the nominal thickness 2 a_max
    HostFrame f2 = make_frame(5, 2, 3);
    const double amax = *std::max_element(f2.radius.begin(), f2.radius.end());
    REQUIRE(f2.dim == 2);
    CHECK(std::vector<double>(e.begin() + 18, e.end()) ==
          std::vector<double>{10, 0, 0, 0, 2 * amax, 0, 0.5, 0, 8});
    lfdem::TrajectoryReader rd(path);
    HostFrame back;
    rd.read_frame(2, back);
    CHECK(back.ly == 0.0);  // readers of 2D files take ly = 0
  }
  // H5MD id = 0 .. N-1; the reduced units named on the particle data
  CHECK(lfdem::h5::read_int32s(f, "/particles/all/id") == std::vector<int>{0, 1, 2, 3, 4});
  for (auto [ds, unit] : std::vector<std::pair<std::string, std::string>>{
           {"/particles/all/position/value", "a_s"}, {"/particles/all/velocity/value", "a_s gammadot0"},
           {"/particles/all/angular_velocity/value", "gammadot0"}, {"/particles/all/box/edges/value", "a_s"},
           {"/particles/all/radius", "a_s"}, {"/particles/all/position/time", "gammadot0-1"}}) {
    INFO(ds);
    hid_t d = H5Dopen2(f, ds.c_str(), H5P_DEFAULT);
    REQUIRE(d >= 0);
    CHECK(lfdem::h5::read_string_attr(d, "reduced_unit") == unit);
    CHECK(H5Aexists(d, "unit") == 0);  // no H5MD unit: MDAnalysis refuses reduced-unit strings
    H5Dclose(d);
  }
  // observables: 4 rows each
  for (const auto& n : lfdem::observable_names()) {
    std::string b = "/observables/" + n;
    INFO(b);
    CHECK(dims(f, (b + "/step").c_str()) == std::vector<hsize_t>{4});
    CHECK(dims(f, (b + "/time").c_str()) == std::vector<hsize_t>{4});
    CHECK(dims(f, (b + "/value").c_str()) == std::vector<hsize_t>{4});
    // what it is, from the registry (src/observables.hpp)
    const lfdem::ObservableDef* d = lfdem::find_observable(n);
    REQUIRE(d != nullptr);
    CHECK(!d->unit.empty());
    CHECK(!d->description.empty());
    hid_t g = H5Gopen2(f, b.c_str(), H5P_DEFAULT);
    REQUIRE(g >= 0);
    CHECK(lfdem::h5::read_string_attr(g, "description") == d->description);
    CHECK(lfdem::h5::read_string_attr(g, "reduced_unit") == d->unit);
    H5Gclose(g);
    CHECK_THAT(lfdem::observables_listing(), Catch::Matchers::ContainsSubstring("  " + n + " "));
  }
  // 13 original + 10 LF_DEM data_ quantities + 30 stress tensor components (5 groups x 6)
  CHECK(lfdem::observable_names().size() == 13 + 10 + 30);
  CHECK(lfdem::h5::read_doubles(f, "/observables/viscosity/value") == std::vector<double>{10, 11, 12, 13});
  CHECK(lfdem::h5::read_doubles(f, "/observables/cg_iterations/value") == std::vector<double>{17, 18, 19, 20});
  // contacts
  CHECK(lfdem::h5::read_int64s(f, "/contacts/step") == std::vector<long long>{0, 10, 20});
  CHECK(lfdem::h5::read_doubles(f, "/contacts/strain") == std::vector<double>{0.0, 0.01, 0.02});
  CHECK(lfdem::h5::read_int64s(f, "/contacts/start") == std::vector<long long>{0, 2, 2});
  CHECK(lfdem::h5::read_int64s(f, "/contacts/count") == std::vector<long long>{2, 0, 3});
  CHECK(dims(f, "/contacts/pairs") == std::vector<hsize_t>{5, 2});
  CHECK(tclass(f, "/contacts/pairs", &sz) == H5T_INTEGER);
  CHECK(sz == 4);
  CHECK(dims(f, "/contacts/state") == std::vector<hsize_t>{5});
  CHECK(tclass(f, "/contacts/state", &sz) == H5T_INTEGER);
  CHECK(sz == 4);
  CHECK(dims(f, "/contacts/normal_force") == std::vector<hsize_t>{5});
  CHECK(dims(f, "/contacts/tangential_force") == std::vector<hsize_t>{5, 3});
  CHECK(dims(f, "/contacts/image") == std::vector<hsize_t>{5, 3});
  CHECK(tclass(f, "/contacts/image", &sz) == H5T_INTEGER);
  CHECK(lfdem::h5::read_int32s(f, "/contacts/pairs") ==
        std::vector<int>{0, 1, 1, 2, 0, 1, 1, 2, 2, 3});
  // parameters
  g = H5Gopen2(f, "/parameters", H5P_DEFAULT);
  REQUIRE(g >= 0);
  CHECK(lfdem::h5::read_string_attr(g, "scene_toml") == scene);
  CHECK(lfdem::h5::read_string_attr(g, "program_version") == "lfdem-kokkos test");
  CHECK(lfdem::h5::read_int_attr(g, "dim") == std::vector<long long>{2});
  CHECK(lfdem::h5::read_int_attr(g, "N") == std::vector<long long>{5});
  H5Gclose(g);
  H5Fclose(f);
  std::remove(path.c_str());
}

TEST_CASE("h5md: the reader gives back every frame", "[io][h5md]") {
  const std::string path = tmp_path("read.h5");
  write_three(path, "scene");
  lfdem::TrajectoryReader r(path);
  CHECK(r.dim() == 2);
  CHECK(r.n() == 5);
  REQUIRE(r.n_frames() == 3);
  CHECK(r.n_observable_rows() == 4);
  CHECK(r.scene_toml() == "scene");
  const int counts[3] = {2, 0, 3};
  for (int t = 0; t < 3; ++t) {
    INFO("frame " << t);
    HostFrame a = make_frame(5, t, counts[t]), b;
    r.read_frame(t, b);
    lfdem_test::check_same_frame(a, b);
    CHECK(b.shear_rate == 1.5);
  }
  HostFrame last;
  r.read_frame(-1, last);
  CHECK(last.step == 20);
  CHECK_THROWS_AS(r.read_frame(3, last), InputError);
  CHECK(r.observable("viscosity").value.size() == 4);
  CHECK_THROWS_AS(r.observable("nope"), InputError);
  std::remove(path.c_str());
}

TEST_CASE("h5md: an existing file is never replaced without force", "[io][h5md]") {
  const std::string path = tmp_path("noover.h5");
  write_three(path, "first");
  lfdem::TrajectoryWriter w;
  try {
    w.create(path, make_frame(5, 0, 0), "second", "v", false);
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK_THAT(std::string(e.what()), ContainsSubstring("exists"));
    CHECK_THAT(std::string(e.what()), ContainsSubstring("--force"));
  }
  lfdem::TrajectoryReader r(path);
  CHECK(r.n_frames() == 3);
  CHECK(r.scene_toml() == "first");
  std::remove(path.c_str());
}

TEST_CASE("h5md: append drops records after the restart step", "[io][h5md]") {
  const std::string path = tmp_path("append.h5");
  write_three(path, "s");  // frames at steps 0, 10, 20; observables at 0, 10, 20, 30
  {
    lfdem::TrajectoryWriter w;
    w.append(path, 2, 5, 10);
    CHECK(w.frames() == 2);
    CHECK(w.observable_rows() == 2);
    HostFrame f = make_frame(5, 5, 1);
    w.write_observables(f.obs);
    w.write_frame(f);
  }
  {
    lfdem::TrajectoryReader r(path);
    REQUIRE(r.n_frames() == 3);
    CHECK(r.frame_steps() == std::vector<long long>{0, 10, 50});
    CHECK(r.observable("strain").step == std::vector<long long>{0, 10, 50});
    HostFrame b;
    r.read_frame(2, b);
    CHECK(b.c_p0.size() == 1);
    CHECK(b.pos == make_frame(5, 5, 1).pos);
  }
  // contact rows: frame 0 had 2, frame 1 none, the new frame 1 -> 3 rows, start of new = 2
  {
    hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    CHECK(lfdem::h5::dims_of(f, "/contacts/state")[0] == 3);
    CHECK(lfdem::h5::read_int64s(f, "/contacts/start") == std::vector<long long>{0, 2, 2});
    H5Fclose(f);
  }
  // a mismatched N is refused
  lfdem::TrajectoryWriter w2;
  CHECK_THROWS_WITH(w2.append(path, 2, 6, 10), ContainsSubstring("N = 5"));
  std::remove(path.c_str());
}

TEST_CASE("h5md: corrupt, truncated and foreign files are clear InputErrors", "[io][h5md]") {
  auto msg = [](const std::string& p) { return lfdem_test::error_of([&] { lfdem::TrajectoryReader r(p); }); };
  const std::string junk = tmp_path("junk.h5");
  { std::ofstream o(junk); o << "this is not HDF5\n"; }
  CHECK_THAT(msg(junk), ContainsSubstring(junk + ": not an HDF5 file"));
  CHECK_THAT(msg(tmp_path("missing.h5")), ContainsSubstring("no such file"));

  // truncated copy of a valid trajectory
  const std::string good = tmp_path("good.h5"), cut = tmp_path("cut.h5");
  write_three(good, "s");
  lfdem_test::copy_prefix(good, cut, 3);
  std::string m = msg(cut);
  CHECK_THAT(m, ContainsSubstring(cut + ": "));
  CHECK(m != "<no error>");

  // an HDF5 file that is not ours
  const std::string foreign = tmp_path("foreign.h5");
  {
    hid_t f = H5Fcreate(foreign.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hid_t g = H5Gcreate2(f, "foo", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Gclose(g);
    H5Fclose(f);
  }
  CHECK_THAT(msg(foreign), ContainsSubstring(foreign + ": not an lfdem trajectory: missing group /h5md"));

  // one dataset missing
  {
    hid_t f = H5Fopen(good.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    REQUIRE(H5Ldelete(f, "/particles/all/velocity/value", H5P_DEFAULT) >= 0);
    H5Fclose(f);
  }
  CHECK_THAT(msg(good), ContainsSubstring("not an lfdem trajectory: missing dataset /particles/all/velocity/value"));
  for (auto& p : {junk, good, cut, foreign}) std::remove(p.c_str());
}

TEST_CASE("h5md: a writer killed by SIGKILL leaves every flushed frame readable", "[io][h5md]") {
  const std::string path = tmp_path("killed.h5");
  const Writer c = fork_writer([&](int fd) {
    lfdem::TrajectoryWriter w;
    HostFrame f = make_frame(3000, 0, 500);
    w.create(path, f, "killed", "v", true);
    for (int t = 0;; ++t) {
      f.step = t;
      f.obs.step = t;
      w.write_observables(f.obs);
      w.write_frame(f);
      int n = t + 1;
      if (::write(fd, &n, sizeof n) != sizeof n) break;
    }
  });
  int n = 0, last = 0;
  while (last < 8 && ::read(c.fd, &n, sizeof n) == sizeof n) last = n;
  CHECK(WIFSIGNALED(kill_child(c)));
  lfdem::TrajectoryReader r(path);
  CHECK(r.n_frames() >= last);
  HostFrame b;
  r.read_frame(last - 1, b);
  CHECK(b.step == last - 1);
  CHECK(b.c_p0.size() == 500);
  std::remove(path.c_str());
}

// Observable rows are queued and written together (src/io/h5md.hpp): before the next frame, by
// flush(), by close(), and when TrajectoryWriter::kRowBatch are queued. A child writes, tells
// the parent how far it got, and waits to be killed with SIGKILL: what the file then holds is
// exactly what those rules put on disk.
TEST_CASE("h5md: queued observable rows reach the file before the next frame, at flush() and every kRowBatch rows",
          "[io][h5md]") {
  // stage: 0 = rows, frame, more rows (queued); 1 = rows, flush(), one more row;
  // 2 = kRowBatch + 3 rows and no frame after the first
  auto killed_child = [](const std::string& path, int stage) {
    const Writer c = fork_writer([&](int fd) {
      lfdem::TrajectoryWriter w;
      HostFrame f = make_frame(4, 0, 1);
      w.create(path, f, "queued", "v", true);
      auto row = [&](int t) {
        HostFrame g = make_frame(4, t, 0);
        w.write_observables(g.obs);
      };
      if (stage == 0) {
        row(0); row(1); row(2);
        w.write_frame(make_frame(4, 2, 1));
        row(3); row(4);
      } else if (stage == 1) {
        row(0); row(1); row(2);
        w.flush();
        row(3);
      } else {
        w.write_frame(make_frame(4, 0, 1));
        for (int t = 0; t < lfdem::TrajectoryWriter::kRowBatch + 3; ++t) row(t);
      }
      int ok = 1;
      if (::write(fd, &ok, sizeof ok) != sizeof ok) return;
      for (;;) ::pause();
    });
    int ok = 0;
    REQUIRE(::read(c.fd, &ok, sizeof ok) == sizeof ok);
    CHECK(WIFSIGNALED(kill_child(c)));
  };
  const std::string path = tmp_path("queued.h5");
  {
    killed_child(path, 0);
    lfdem::TrajectoryReader r(path);
    CHECK(r.n_frames() == 1);
    CHECK(r.n_observable_rows() == 3);  // rows 3 and 4 were queued after the frame
    CHECK(r.observable("viscosity").value == std::vector<double>{10, 11, 12});
    CHECK(r.observable("strain").step == std::vector<long long>{0, 10, 20});
  }
  {
    killed_child(path, 1);
    lfdem::TrajectoryReader r(path);
    CHECK(r.n_frames() == 0);
    CHECK(r.n_observable_rows() == 3);
    CHECK(r.observable("cg_iterations").value == std::vector<double>{17, 18, 19});
  }
  {
    killed_child(path, 2);
    lfdem::TrajectoryReader r(path);
    CHECK(r.n_frames() == 1);
    CHECK(r.n_observable_rows() == lfdem::TrajectoryWriter::kRowBatch);
    const auto& v = r.observable("viscosity").value;
    REQUIRE(v.size() == (size_t)lfdem::TrajectoryWriter::kRowBatch);
    CHECK(v.front() == 10);
    CHECK(v.back() == 10 + lfdem::TrajectoryWriter::kRowBatch - 1);
  }
  {  // close() (and the destructor) writes what is queued
    {
      lfdem::TrajectoryWriter w;
      w.create(path, make_frame(4, 0, 1), "queued", "v", true);
      for (int t = 0; t < 5; ++t) w.write_observables(make_frame(4, t, 0).obs);
      CHECK(w.observable_rows() == 5);
    }
    lfdem::TrajectoryReader r(path);
    CHECK(r.n_observable_rows() == 5);
    CHECK(r.observable("viscosity").value == std::vector<double>{10, 11, 12, 13, 14});
  }
  std::remove(path.c_str());
}
