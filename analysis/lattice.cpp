#include "analysis/lattice.hpp"

#include <cstdlib>
#include <utility>

namespace lfdem::analysis {

std::vector<IVec> hermite_normal_form(const std::vector<IVec>& gens, int dim) {
  std::vector<IVec> rows;
  for (const auto& g : gens) {
    bool nz = false;
    for (int d = 0; d < dim; ++d) nz |= g[d] != 0;
    if (nz) rows.push_back(g);
  }
  std::vector<IVec> out;
  int col = 0;
  while (!rows.empty() && col < dim) {
    // Euclid on column `col` over all remaining rows until at most one has a nonzero entry.
    for (;;) {
      int piv = -1;
      for (size_t i = 0; i < rows.size(); ++i)
        if (rows[i][col] != 0 && (piv < 0 || std::llabs(rows[i][col]) < std::llabs(rows[piv][col]))) piv = (int)i;
      if (piv < 0) break;
      bool others = false;
      for (size_t i = 0; i < rows.size(); ++i) {
        if ((int)i == piv || rows[i][col] == 0) continue;
        long long q = rows[i][col] / rows[piv][col];
        for (int d = 0; d < dim; ++d) rows[i][d] -= q * rows[piv][d];
        if (rows[i][col] != 0) others = true;
      }
      if (!others) {
        IVec p = rows[piv];
        if (p[col] < 0)
          for (int d = 0; d < dim; ++d) p[d] = -p[d];
        out.push_back(p);
        rows.erase(rows.begin() + piv);
        break;
      }
    }
    // drop zero rows
    std::vector<IVec> keep;
    for (const auto& r : rows) {
      bool nz = false;
      for (int d = 0; d < dim; ++d) nz |= r[d] != 0;
      if (nz) keep.push_back(r);
    }
    rows.swap(keep);
    ++col;
  }
  // reduce entries above pivots into [0, pivot)
  for (size_t i = 0; i < out.size(); ++i) {
    int pc = 0;
    while (out[i][pc] == 0) ++pc;
    for (size_t j = 0; j < i; ++j) {
      long long p = out[i][pc];
      long long q = out[j][pc] / p;
      if (out[j][pc] - q * p < 0) --q;
      if (q != 0)
        for (int d = 0; d < dim; ++d) out[j][d] -= q * out[i][d];
    }
  }
  for (auto& r : out)
    for (int d = dim; d < 3; ++d) r[d] = 0;
  return out;
}

bool same_lattice(const std::vector<IVec>& a, const std::vector<IVec>& b, int dim) {
  return hermite_normal_form(a, dim) == hermite_normal_form(b, dim);
}

}  // namespace lfdem::analysis
