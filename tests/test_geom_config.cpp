// The bidisperse generator and LF_DEM configuration files.
#include <catch2/catch_test_macros.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>
#include <unistd.h>

#include <Kokkos_Core.hpp>

#include "src/core/errors.hpp"
#include "src/initial_config.hpp"
#include "tests/test_paths.hpp"

using namespace lfdem;

namespace {
const double kPi = 3.14159265358979323846;

double packing_fraction(const InitialConfig& c) {
  double s = 0;
  for (double a : c.radius) s += c.dim == 2 ? kPi * a * a : 4.0 / 3.0 * kPi * a * a * a;
  return s / (c.dim == 2 ? c.lx * c.lz : c.lx * c.ly * c.lz);
}

// minimum over pairs of the gap h = r - a_i - a_j (periodic minimum image, D = 0)
double min_gap(const InitialConfig& c) {
  double mg = 1e300;
  const double L[3] = {c.lx, c.ly, c.lz};
  for (int i = 0; i < c.n(); ++i)
    for (int j = i + 1; j < c.n(); ++j) {
      double r2 = 0;
      for (int k = 0; k < 3; ++k) {
        double d = c.pos[3 * j + k] - c.pos[3 * i + k];
        if (L[k] > 0) d -= L[k] * std::round(d / L[k]);
        r2 += d * d;
      }
      mg = std::min(mg, std::sqrt(r2) - c.radius[i] - c.radius[j]);
    }
  return mg;
}

std::string tmpfile(const std::string& name) {
  return std::string("/tmp/lfdem_geom_test_") + std::to_string(::getpid()) + "_" + name;
}
}  // namespace

TEST_CASE("bidisperse generator: counts, exact phi, no overlaps, in the box", "[geom]") {
  struct Case { int dim, N; double phi; int ns, nl; };
  // N_s / N_l from the shares: 2D ratio 1.96, 3D 2.744 (LF_DEM's 147 + 53 for N = 200)
  const Case cases[] = {{2, 2000, 0.76, 1324, 676}, {3, 200, 0.45, 147, 53},
                        {2, 10, 0.7, -1, -1},      {3, 10, 0.5, -1, -1},
                        {3, 1000, 0.6, -1, -1},    {2, 3000, 0.82, -1, -1}};
  for (const Case& k : cases) {
    INFO("dim " << k.dim << " N " << k.N << " phi " << k.phi);
    auto c = generate_bidisperse(k.dim, k.N, 1.4, 0.5, k.phi, 12345);
    REQUIRE(c.n() == k.N);
    int nl = 0;
    for (int s : c.species) nl += s;
    if (k.ns >= 0) {
      CHECK(nl == k.nl);
      CHECK(k.N - nl == k.ns);
    }
    for (int i = 0; i < c.n(); ++i) CHECK(c.radius[i] == (c.species[i] ? 1.4 : 1.0));
    CHECK(std::fabs(packing_fraction(c) - k.phi) <= 1e-12 * k.phi);
    CHECK(c.lx == c.lz);
    if (k.dim == 2) {
      CHECK(c.ly == 0.0);
    } else {
      CHECK(c.ly == c.lx);
    }
    for (int i = 0; i < c.n(); ++i) {
      CHECK(c.pos[3 * i] >= 0);
      CHECK(c.pos[3 * i] < c.lx);
      CHECK(c.pos[3 * i + 2] >= 0);
      CHECK(c.pos[3 * i + 2] < c.lz);
      if (k.dim == 2) CHECK(c.pos[3 * i + 1] == 0.0);
    }
    if (k.N <= 3000) CHECK(min_gap(c) >= 0.0);
  }
  // LF_DEM's check configuration's box: N = 200, phi = 0.45 -> L = 13.9626
  auto c = generate_bidisperse(3, 200, 1.4, 0.5, 0.45, 1);
  CHECK(std::fabs(c.lx - 13.9626) < 1e-4);
}

TEST_CASE("bidisperse generator is deterministic in the seed and independent of threads",
          "[geom]") {
  auto a = generate_bidisperse(2, 1500, 1.4, 0.5, 0.78, 7);
  auto b = generate_bidisperse(2, 1500, 1.4, 0.5, 0.78, 8);
  // Kokkos' host space with its thread count does not enter: the generator is host-serial.
  // Run it on other std::threads concurrently and check bitwise equality.
  InitialConfig t1, t2;
  std::thread th1([&] { t1 = generate_bidisperse(2, 1500, 1.4, 0.5, 0.78, 7); });
  std::thread th2([&] { t2 = generate_bidisperse(2, 1500, 1.4, 0.5, 0.78, 7); });
  th1.join();
  th2.join();
  auto a2 = generate_bidisperse(2, 1500, 1.4, 0.5, 0.78, 7);
  CHECK(a.pos == a2.pos);
  CHECK(a.pos == t1.pos);
  CHECK(a.pos == t2.pos);
  CHECK(a.radius == a2.radius);
  CHECK(a.pos != b.pos);
  INFO("Kokkos host concurrency " << Kokkos::DefaultHostExecutionSpace().concurrency());
  auto c3 = generate_bidisperse(3, 400, 1.4, 0.5, 0.55, 99);
  auto c4 = generate_bidisperse(3, 400, 1.4, 0.5, 0.55, 99);
  CHECK(c3.pos == c4.pos);
}

TEST_CASE("bidisperse generator rejects impossible input with InputError", "[geom]") {
  CHECK_THROWS_AS(generate_bidisperse(2, 100, 1.4, 0.5, 0.85, 1), InputError);
  CHECK_THROWS_AS(generate_bidisperse(3, 100, 1.4, 0.5, 0.65, 1), InputError);
  CHECK_THROWS_AS(generate_bidisperse(2, 100, 1.4, 0.5, 0.0, 1), InputError);
  CHECK_THROWS_AS(generate_bidisperse(2, 100, 1.4, 0.5, -0.3, 1), InputError);
  CHECK_THROWS_AS(generate_bidisperse(2, 1, 1.4, 0.5, 0.5, 1), InputError);
  CHECK_THROWS_AS(generate_bidisperse(2, 100, 0.9, 0.5, 0.5, 1), InputError);
  CHECK_THROWS_AS(generate_bidisperse(2, 100, 1.4, 1.5, 0.5, 1), InputError);
  CHECK_THROWS_AS(generate_bidisperse(4, 100, 1.4, 0.5, 0.5, 1), InputError);
  CHECK_THROWS_AS(generate_bidisperse(3, 2, 3.0, 0.95, 0.6, 1), InputError);  // box < diameter
  try {
    generate_bidisperse(2, 100, 1.4, 0.5, 0.9, 1);
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("phi") != std::string::npos);
  }
}

TEST_CASE("LF_DEM reader reads the reference configuration", "[geom]") {
  const std::string path =
      lfdem_test::shared_dir() + "/reference/lfdem/D3N200VF0.45Bidi1.4_0.5Cubic_1.dat";
  auto c = read_lfdem_config(path);
  CHECK(c.dim == 3);
  REQUIRE(c.n() == 200);
  int n1 = 0, n14 = 0;
  for (int i = 0; i < c.n(); ++i) {
    n1 += c.radius[i] == 1.0;
    n14 += c.radius[i] == 1.4;
    CHECK(c.species[i] == (c.radius[i] == 1.4 ? 1 : 0));
  }
  CHECK(n1 == 147);
  CHECK(n14 == 53);
  CHECK(c.lx == 13.9626);
  CHECK(c.ly == 13.9626);
  CHECK(c.lz == 13.9626);
  CHECK(c.shear_disp == 0.0);
  CHECK(std::fabs(packing_fraction(c) - 0.45) < 1e-4);
  // first particle as in the file
  CHECK(c.pos[0] == 6.58689);
  CHECK(c.pos[1] == 10.1323);
  CHECK(c.pos[2] == 13.892);
}

TEST_CASE("LF_DEM writer/reader round trip (2D and 3D), dispx/dispy headers", "[geom]") {
  for (int dim : {2, 3}) {
    auto c = generate_bidisperse(dim, 300, 1.4, 0.5, dim == 2 ? 0.7 : 0.5, 3);
    c.shear_disp = 1.25;
    const std::string f = tmpfile("rt" + std::to_string(dim) + ".dat");
    write_lfdem_config(f, c);
    auto r = read_lfdem_config(f);
    CHECK(r.dim == dim);
    CHECK(r.lx == c.lx);
    CHECK(r.ly == c.ly);
    CHECK(r.lz == c.lz);
    CHECK(r.shear_disp == c.shear_disp);
    CHECK(r.pos == c.pos);
    CHECK(r.radius == c.radius);
    CHECK(r.species == c.species);
    std::remove(f.c_str());
  }
  const std::string f = tmpfile("dispxy.dat");
  {
    std::ofstream o(f);
    o << "# np1 np2 vf lx ly lz vf1 vf2 dispx dispy\n# 1 1 0.1 20 0 20 0.05 0.05 3.5 0\n"
      << "1 0 2 1\n5 0 25 1.4 0 0 0 1\n";  // above the top (LE wrap); extra columns ignored
  }
  auto r = read_lfdem_config(f);
  CHECK(r.dim == 2);
  CHECK(r.shear_disp == 3.5);
  REQUIRE(r.n() == 2);
  CHECK(std::fabs(r.pos[5] - 5.0) < 1e-12);
  CHECK(std::fabs(r.pos[3] - 1.5) < 1e-12);  // x - D_x
  CHECK(r.species[1] == 1);
  std::remove(f.c_str());
}

TEST_CASE("LF_DEM reader: malformed files give InputError naming file and line", "[geom]") {
  auto expect = [](const std::string& body, const std::string& line_tag) {
    const std::string f = tmpfile("bad.dat");
    {
      std::ofstream o(f);
      o << body;
    }
    try {
      read_lfdem_config(f);
      FAIL("no InputError for: " << body);
    } catch (const InputError& e) {
      const std::string m = e.what();
      INFO(m);
      CHECK(m.find(f) != std::string::npos);
      CHECK(m.find(line_tag) != std::string::npos);
    }
    std::remove(f.c_str());
  };
  const std::string hdr = "# np1 np2 vf lx ly lz vf1 vf2 disp\n# 1 1 0.1 10 10 10 0.05 0.05 0\n";
  expect(hdr + "1 2 3 1\n1 2 x 1\n", "line 4");
  expect(hdr + "1 2 3 1\n1 2 3\n", "line 4");
  expect(hdr + "1 2 3 -1\n", "line 3");
  expect("1 2 3 1\n", "line 1");
  expect("# np1 np2 vf lx ly lz vf1 vf2 disp\n# 1 1 0.1 10 10\n1 2 3 1\n", "line 2");
  expect(hdr + "1 2 3 1\n", "line");  // np1 + np2 = 2, one particle
  CHECK_THROWS_AS(read_lfdem_config("/nonexistent/file.dat"), InputError);
}
