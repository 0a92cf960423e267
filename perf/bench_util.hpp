#pragma once
// Small helpers shared by the perf/ benchmarks.
#include <chrono>
#include <string>
#include <vector>

namespace lfdem_bench {
// wall-clock seconds
inline double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
// "a,b,c" -> {"a", "b", "c"}
inline std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> v;
  size_t pos = 0;
  while (pos <= s.size()) {
    size_t q = s.find(',', pos);
    v.push_back(s.substr(pos, q == std::string::npos ? std::string::npos : q - pos));
    if (q == std::string::npos) break;
    pos = q + 1;
  }
  return v;
}
}  // namespace lfdem_bench
