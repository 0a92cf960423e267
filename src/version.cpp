// Program version string.
#include <string>
namespace lfdem { std::string program_version() { return std::string("lfdem-kokkos ") + LFDEM_VERSION_STRING; } }
