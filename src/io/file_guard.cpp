// File-system guards of `lfdem run` (see file_guard.hpp).
#include "src/io/file_guard.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <sys/types.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include "src/core/errors.hpp"

namespace lfdem {

namespace {

void split_path(const std::string& path, std::string& dir, std::string& base) {
  std::string p = path;
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  auto s = p.find_last_of('/');
  if (s == std::string::npos) { dir = "."; base = p; }
  else { dir = s == 0 ? "/" : p.substr(0, s); base = p.substr(s + 1); }
}

}  // namespace

std::string canonical_path(const std::string& path, const std::string& role) {
  if (path.empty()) throw InputError(role + ": empty path");
  char buf[PATH_MAX];
  if (::realpath(path.c_str(), buf)) return buf;
  std::string dir, base;
  split_path(path, dir, base);
  if (!::realpath(dir.c_str(), buf))
    throw InputError(role + " " + path + ": directory " + dir + " does not exist");
  std::string d = buf;
  return d == "/" ? "/" + base : d + "/" + base;
}

bool same_file(const std::string& a, const std::string& b) {
  if (a.empty() || b.empty()) return false;
  struct stat sa, sb;
  if (::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0)
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  try {
    return canonical_path(a, "") == canonical_path(b, "");
  } catch (const InputError&) {
    return false;
  }
}

void require_writable_dir(const std::string& path, const std::string& role) {
  std::string dir, base;
  split_path(path, dir, base);
  struct stat st;
  if (::stat(dir.c_str(), &st) != 0)
    throw InputError(role + " " + path + ": directory " + dir + " does not exist");
  if (!S_ISDIR(st.st_mode)) throw InputError(role + " " + path + ": " + dir + " is not a directory");
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    throw InputError(role + " " + path + ": directory " + dir + " is not writable");
  struct stat sf;
  if (::stat(path.c_str(), &sf) == 0 && S_ISDIR(sf.st_mode))
    throw InputError(role + " " + path + ": is a directory");
}

void FileLock::acquire(const std::string& path, const std::string& role) {
  release();
  const std::string lp = path + ".lock";
  for (int attempt = 0; attempt < 8; ++attempt) {
    int fd = ::open(lp.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0)
      throw InputError(role + " " + path + ": cannot create the lock file " + lp + ": " +
                       std::strerror(errno));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int e = errno;
      char buf[32] = {0};
      ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
      ::close(fd);
      if (e != EWOULDBLOCK)
        throw InputError(role + " " + path + ": cannot lock " + lp + ": " + std::strerror(e));
      std::string pid = n > 0 ? std::string(buf, (size_t)n) : std::string();
      while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
      throw InputError(role + " " + path + ": is being written by " +
                       (pid.empty() ? std::string("another process") : "process " + pid) +
                       " (lock file " + lp + "); not touching it");
    }
    // the file we locked must still be the one at lp (a releasing holder unlinks it)
    struct stat a, b;
    if (::fstat(fd, &a) == 0 && ::stat(lp.c_str(), &b) == 0 && a.st_dev == b.st_dev &&
        a.st_ino == b.st_ino) {
      const std::string me = std::to_string((long)::getpid()) + "\n";
      if (::ftruncate(fd, 0) == 0) {
        ssize_t w = ::pwrite(fd, me.data(), me.size(), 0);
        (void)w;
      }
      fd_ = fd;
      lock_path_ = lp;
      return;
    }
    ::close(fd);
  }
  throw InputError(role + " " + path + ": cannot take the lock " + lp + " (it keeps changing)");
}

void FileLock::release() {
  if (fd_ < 0) return;
  ::unlink(lock_path_.c_str());  // while still holding it
  ::close(fd_);
  fd_ = -1;
  lock_path_.clear();
}

long long mtime_ns(const std::string& path) {
  struct stat sb;
  if (::stat(path.c_str(), &sb) != 0) return -1;
  return (long long)sb.st_mtim.tv_sec * 1000000000LL + sb.st_mtim.tv_nsec;
}

long long free_bytes(const std::string& path) {
  struct statvfs v;
  std::string p = path;
  struct stat st;
  if (::stat(p.c_str(), &st) != 0) {
    std::string base;
    split_path(path, p, base);
  }
  if (::statvfs(p.c_str(), &v) != 0) return -1;
  return (long long)v.f_bavail * (long long)v.f_frsize;
}

std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h) {
  const unsigned char* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

std::string hex64(std::uint64_t v) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", (unsigned long long)v);
  return b;
}

std::uint64_t random_u64() {
  std::uint64_t v = 0;
  std::ifstream f("/dev/urandom", std::ios::binary);
  if (f.read(reinterpret_cast<char*>(&v), sizeof v) && v != 0) return v;
  const auto t = (std::uint64_t)std::chrono::high_resolution_clock::now().time_since_epoch().count();
  v = t ^ ((std::uint64_t)::getpid() << 32);
  v ^= v >> 33;
  v *= 0xff51afd7ed558ccdull;
  v ^= v >> 33;
  return v ? v : 1;
}

}  // namespace lfdem
