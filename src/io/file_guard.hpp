#pragma once
// File-system guards of `lfdem run`: canonical paths (to refuse two roles naming one file),
// writable-directory checks at start, advisory locks on the files a run writes, free-space
// checks, and a 64-bit FNV-1a hash for checksums and run identities.
#include <cstddef>
#include <cstdint>
#include <string>

namespace lfdem {

// The canonical absolute path of `path`, also when the file does not exist yet:
// realpath(dirname) + "/" + basename. InputError "<role> <path>: directory <dir> does not exist"
// when the directory is missing (role e.g. "--checkpoint").
std::string canonical_path(const std::string& path, const std::string& role);

// True when a and b name the same file: equal canonical paths, or (both existing) the same
// device and inode (hard links). Either may not exist yet.
bool same_file(const std::string& a, const std::string& b);

// InputError unless the directory of `path` exists, is a directory and is writable.
void require_writable_dir(const std::string& path, const std::string& role);

// Advisory exclusive lock held while a run writes `path`: flock(2) on the side file
// "<path>.lock", which holds the pid of the holder. acquire() throws InputError naming the
// pid that holds it ("... is being written by process 1234 (lock file ...)"). The lock file is
// removed by release() / the destructor; a run killed by SIGKILL leaves a stale, unlocked lock
// file that the next acquire() takes over. Locks are per open file: two FileLock objects of
// one process on the same path also exclude each other.
class FileLock {
 public:
  FileLock() = default;
  ~FileLock() { release(); }
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  void acquire(const std::string& path, const std::string& role);
  void release();
  bool held() const { return fd_ >= 0; }
  const std::string& lock_path() const { return lock_path_; }

 private:
  int fd_ = -1;
  std::string lock_path_;
};

// Bytes free for an unprivileged writer on the file system holding `path` (its directory when
// it does not exist); -1 when unknown.
long long free_bytes(const std::string& path);

// The modification time of `path` in nanoseconds since the epoch; -1 when it does not exist.
long long mtime_ns(const std::string& path);

// FNV-1a 64-bit, chainable: h = fnv1a(data, n, h).
constexpr std::uint64_t kFnvOffset = 1469598103934665603ull;
std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h = kFnvOffset);
inline std::uint64_t fnv1a(const std::string& s, std::uint64_t h = kFnvOffset) {
  return fnv1a(s.data(), s.size(), h);
}
std::string hex64(std::uint64_t v);  // 16 lower-case hex digits
// A random 64-bit number (getrandom / /dev/urandom, else time and pid mixed).
std::uint64_t random_u64();

}  // namespace lfdem
