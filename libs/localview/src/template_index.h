#pragma once
// A coarse index in front of the shift search (issue "Performance", item 5): an HNSW graph
// (hnswlib, Debian libhnswlib-dev) over a small descriptor of every stored template, so that a
// frame runs the exact shift search on a few hundred candidates instead of every template.
// The descriptor is the template 2x2-averaged (64x16 -> 32x8, rounded to bytes) without a margin
// of ceil(max_shift / 2) coarse columns on either side, compared by the sum of absolute
// differences (the exact search's measure; SSE2 psadbw, 13 instructions for 208 bytes). A query
// is looked up once per template-column shift (the window moved by -max_shift .. +max_shift
// template columns), so a revisit seen up to max_shift columns to the side, at any phase of the
// 2x2 grid, still finds its template. Deterministic (one thread, the seed of the options,
// insertion order, integer distances). LocalViewCells uses it above index.min_templates cells;
// bench_localview BM_Indexed* measures its cost and its recall of the exhaustive search's best
// template.
#include <cogmap/localview/local_view_cells.h>
#include <cogmap/localview/view_template.h>

#include <cstdint>
#include <memory>
#include <vector>

namespace hnswlib {
template <typename T>
class SpaceInterface;
template <typename T>
class HierarchicalNSW;
}  // namespace hnswlib

namespace cogmap::localview {

class TemplateIndex {
 public:
  // max_shift: template columns, as LocalViewOptions::max_shift.
  TemplateIndex(int template_width, int template_height, int max_shift, TemplateIndexOptions o);
  ~TemplateIndex();
  TemplateIndex(const TemplateIndex&) = delete;
  TemplateIndex& operator=(const TemplateIndex&) = delete;
  // Stores `t` under the next id (0, 1, ...: the cells' ids).
  void Add(const ViewTemplate& t);
  std::size_t size() const { return size_; }
  // Ids of the stored templates nearest to `query` at some shift, ascending, unique.
  std::vector<std::uint32_t> Candidates(const ViewTemplate& query) const;

 private:
  // The descriptor of `t` with its window moved by `shift` template columns.
  std::vector<std::uint8_t> Descriptor(const ViewTemplate& t, int shift) const;

  int width_, height_, max_shift_;
  TemplateIndexOptions options_;
  int margin_;  ///< coarse columns left out on either side
  int cols_;    ///< coarse columns in the descriptor
  std::size_t size_ = 0, capacity_ = 0;
  std::unique_ptr<hnswlib::SpaceInterface<int>> space_;
  std::unique_ptr<hnswlib::HierarchicalNSW<int>> hnsw_;
};

}  // namespace cogmap::localview
