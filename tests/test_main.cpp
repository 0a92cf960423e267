// Catch2 v3 main that owns Kokkos' lifetime. Listing (--list-*, used by catch_discover_tests)
// skips Kokkos initialisation so Kokkos' stdout warnings cannot confuse test discovery.
#include <Kokkos_Core.hpp>
#include <catch2/catch_session.hpp>
#include <cstring>

int main(int argc, char* argv[]) {
  bool listing = false;
  for (int i = 1; i < argc; ++i)
    if (std::strncmp(argv[i], "--list", 6) == 0 || std::strcmp(argv[i], "-h") == 0 ||
        std::strcmp(argv[i], "--help") == 0)
      listing = true;
  if (listing) return Catch::Session().run(argc, argv);
  Kokkos::initialize(argc, argv);
  int rc = Catch::Session().run(argc, argv);
  Kokkos::finalize();
  return rc;
}
