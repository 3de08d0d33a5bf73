#pragma once
// A coarse index in front of the shift search (issue "Performance", item 5): an HNSW graph
// (hnswlib, Debian libhnswlib-dev) over a small descriptor of every stored template, so that a
// frame runs the exact shift search on a few hundred candidates instead of every template.
// The descriptor is the template 2x2-averaged (64x16 -> 32x8) without a margin of
// ceil(max_shift / 2) coarse columns on either side; a query is looked up once per coarse
// shift (the margin moved left or right), so a revisit seen up to max_shift template columns
// to the side still finds its template. Deterministic (one thread, the seed of the options,
// insertion order). LocalViewCells uses it above index.min_templates cells; bench_localview
// BM_Indexed* measures its cost and its recall of the exhaustive search's best template.
#include <cogmap/localview/local_view_cells.h>
#include <cogmap/localview/view_template.h>

#include <cstdint>
#include <memory>
#include <vector>

namespace hnswlib {
class L2Space;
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
  // Ids of the stored templates nearest to `query` at some coarse shift, ascending, unique.
  std::vector<std::uint32_t> Candidates(const ViewTemplate& query) const;

 private:
  std::vector<float> Descriptor(const ViewTemplate& t, int coarse_shift) const;

  int width_, height_;
  TemplateIndexOptions options_;
  int margin_;  ///< coarse columns left out on either side
  std::size_t size_ = 0, capacity_ = 0;
  std::unique_ptr<hnswlib::L2Space> space_;
  std::unique_ptr<hnswlib::HierarchicalNSW<float>> hnsw_;
};

}  // namespace cogmap::localview
