#pragma once
// Why a file cannot be opened as HDF5, for error messages (header-only: used by src/ and by
// analysis/, which does not link the core library).
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

namespace lfdem {
namespace h5 {

// "truncated: the file holds X bytes, its HDF5 superblock says Y ..." when the superblock's
// end-of-file address lies beyond the file's size; else a generic "corrupt or truncated".
inline std::string open_failure_reason(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return std::string("cannot be read: ") + std::strerror(errno);
  std::fseek(f, 0, SEEK_END);
  const long long size = std::ftell(f);
  unsigned char b[128];
  long long eof = -1;
  // the superblock sits at 0, 512, 1024, ...
  for (long long base = 0; base < size && base <= (1LL << 20) && eof < 0; base = base ? 2 * base : 512) {
    std::fseek(f, (long)base, SEEK_SET);
    size_t n = std::fread(b, 1, sizeof b, f);
    if (n < 24 || std::memcmp(b, "\x89HDF\r\n\x1a\n", 8) != 0) continue;
    const int ver = b[8];
    int so = 0, at = 0;
    if (ver == 0 || ver == 1) { so = b[13]; at = 24 + (ver == 1 ? 4 : 0) + 2 * so; }
    else if (ver == 2 || ver == 3) { so = b[9]; at = 12 + 2 * so; }
    else break;
    if ((so != 4 && so != 8) || at + so > (int)n) break;
    unsigned long long v = 0;
    for (int k = so - 1; k >= 0; --k) v = (v << 8) | b[at + k];
    eof = (long long)v + base;
  }
  std::fclose(f);
  if (eof > size)
    return "truncated: the file holds " + std::to_string(size) + " bytes, its HDF5 superblock says " +
           std::to_string(eof) + " (an interrupted copy or a full disk?)";
  return "corrupt or truncated (HDF5 cannot open it)";
}

}  // namespace h5
}  // namespace lfdem
