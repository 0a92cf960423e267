#pragma once
// Helpers of the I/O tests: a scratch directory per test file and process, whole files, the
// message of the error a call throws.
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <iterator>
#include <string>

#include "src/core/errors.hpp"

namespace lfdem_test {

// /tmp/lfdem_test_<tag>_<pid>, created at the first call
inline std::string scratch_dir(const std::string& tag) {
  const std::string d = "/tmp/lfdem_test_" + tag + "_" + std::to_string((long)::getpid());
  ::mkdir(d.c_str(), 0755);
  return d;
}

inline bool exists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

// size in bytes, -1 where the file does not exist
inline long long file_size(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 ? (long long)st.st_size : -1;
}

// the whole file ("" where it cannot be read)
inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

inline void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), (std::streamsize)bytes.size());
}

// `to` = the first size/divisor bytes of `from` (a file cut short, as by a crash)
inline void copy_prefix(const std::string& from, const std::string& to, size_t divisor) {
  const std::string all = read_file(from);
  write_file(to, all.substr(0, all.size() / divisor));
}

// what() of the E that f() throws, "<no error>" where it throws none
template <class E = lfdem::InputError, class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "<no error>";
}

}  // namespace lfdem_test
