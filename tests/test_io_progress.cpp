// Progress report: plain lines at every 10% when not a terminal, nothing with quiet, the
// refreshing line on a terminal; durations.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <cstdio>
#include <string>

#include "src/progress.hpp"

using Catch::Matchers::ContainsSubstring;

namespace {
std::string drain(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string s;
  char buf[512];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
  return s;
}
size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}
}  // namespace

TEST_CASE("progress: plain lines every 10% off a terminal", "[io][progress]") {
  std::FILE* f = std::tmpfile();
  lfdem::Progress p(0.0, 1.0, false, 0, f);
  lfdem::Observables o;
  o.viscosity = 12.5;
  o.shear_rate = 8.0;
  o.dt = 1e-4;
  o.cg_iterations = 42;
  for (int i = 1; i <= 100; ++i) p.update(0.01 * i, i, o);
  p.finish();
  std::string s = drain(f);
  CHECK(count(s, "\n") == 10);
  CHECK_THAT(s, ContainsSubstring("strain 1.0000 / 1 (100.0%)"));
  CHECK_THAT(s, ContainsSubstring("eta_r 12.5"));
  CHECK_THAT(s, ContainsSubstring("gdot 8"));
  CHECK_THAT(s, ContainsSubstring("CG 42"));
  CHECK_THAT(s, ContainsSubstring("ETA"));
  CHECK(s.find('\r') == std::string::npos);
  std::fclose(f);
}

TEST_CASE("progress: quiet prints nothing, a terminal gets one refreshing line", "[io][progress]") {
  lfdem::Observables o;
  std::FILE* f = std::tmpfile();
  {
    lfdem::Progress q(0.0, 1.0, true, 0, f);
    for (int i = 1; i <= 10; ++i) q.update(0.1 * i, i, o);
    q.finish();
  }
  CHECK(drain(f).empty());
  std::fclose(f);
  f = std::tmpfile();
  lfdem::Progress t(0.0, 1.0, false, 1, f);
  t.update(1.0, 5, o);  // the last update is always shown
  t.message("a message");
  t.finish();
  std::string s = drain(f);
  CHECK_THAT(s, ContainsSubstring("\r\033[K"));
  CHECK_THAT(s, ContainsSubstring("a message\n"));
  std::fclose(f);
  CHECK(lfdem::format_duration(5.25) == "5.2s");
  CHECK(lfdem::format_duration(125) == "2m05s");
  CHECK(lfdem::format_duration(3725) == "1h02m05s");
}
