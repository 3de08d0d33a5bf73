#include "template_index.h"

#include "sad_sse2.h"

// hnswlib's header defines non-inline functions: this must stay the only file including it.
#include <hnswlib/hnswlib.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

namespace cogmap::localview {
namespace {

// Sum of absolute differences of two descriptors of *param bytes (a multiple of 16, zero
// padded): the measure of the exact search, on bytes, where hnswlib's L2Space would compare
// four times as many bytes of floats.
int DescriptorSad(const void* a, const void* b, const void* param) {
  const std::size_t n = *static_cast<const std::size_t*>(param);
  const auto* x = static_cast<const std::uint8_t*>(a);
  const auto* y = static_cast<const std::uint8_t*>(b);
#if defined(__SSE2__)
  return static_cast<int>(
      SadTotal(AccumulateSad(_mm_setzero_si128(), x, y, static_cast<int>(n / 16))));
#else
  int sum = 0;
  for (std::size_t i = 0; i < n; ++i) sum += std::abs(int(x[i]) - int(y[i]));
  return sum;
#endif
}

class SadSpace : public hnswlib::SpaceInterface<int> {
 public:
  explicit SadSpace(std::size_t bytes) : bytes_((bytes + 15) / 16 * 16) {}
  std::size_t get_data_size() override { return bytes_; }
  hnswlib::DISTFUNC<int> get_dist_func() override { return &DescriptorSad; }
  void* get_dist_func_param() override { return &bytes_; }

 private:
  std::size_t bytes_;
};

}  // namespace

TemplateIndex::TemplateIndex(int template_width, int template_height, int max_shift,
                             TemplateIndexOptions o)
    : width_(template_width), height_(template_height), max_shift_(max_shift), options_(o) {
  margin_ = (max_shift + 1) / 2;
  cols_ = width_ / 2 - 2 * margin_;
  if (cols_ < 1 || height_ < 2 || max_shift < 0)
    throw std::invalid_argument("TemplateIndex: template too small");
  space_ = std::make_unique<SadSpace>(static_cast<std::size_t>(cols_ * (height_ / 2)));
  capacity_ = 1024;
  hnsw_ = std::make_unique<hnswlib::HierarchicalNSW<int>>(
      space_.get(), capacity_, static_cast<std::size_t>(o.links),
      static_cast<std::size_t>(o.ef_construction), static_cast<std::size_t>(o.seed));
  hnsw_->setEf(static_cast<std::size_t>(std::max(o.ef_search, o.neighbours)));
}

TemplateIndex::~TemplateIndex() = default;

std::vector<std::uint8_t> TemplateIndex::Descriptor(const ViewTemplate& t, int shift) const {
  const int rows = height_ / 2;
  std::vector<std::uint8_t> d(space_->get_data_size(), 0);
  for (int y = 0; y < rows; ++y) {
    const std::uint8_t* a = t.row(2 * y);
    const std::uint8_t* b = t.row(2 * y + 1);
    std::uint8_t* out = d.data() + static_cast<std::size_t>(y) * cols_;
    for (int c = 0; c < cols_; ++c) {
      const int x = 2 * (c + margin_) + shift;  // in [0, width - 2] for |shift| <= max_shift
      out[c] = static_cast<std::uint8_t>((a[x] + a[x + 1] + b[x] + b[x + 1] + 2) / 4);
    }
  }
  return d;
}

void TemplateIndex::Add(const ViewTemplate& t) {
  if (t.width != width_ || t.height != height_)
    throw std::invalid_argument("TemplateIndex: template size differs");
  if (size_ == capacity_) {
    capacity_ *= 2;
    hnsw_->resizeIndex(capacity_);
  }
  hnsw_->addPoint(Descriptor(t, 0).data(), size_);
  ++size_;
}

std::vector<std::uint32_t> TemplateIndex::Candidates(const ViewTemplate& query) const {
  std::vector<std::uint32_t> ids;
  if (size_ == 0) return ids;
  const std::size_t k = std::min<std::size_t>(options_.neighbours, size_);
  // Every template-column shift, not only whole coarse columns: a revisit seen an odd number of
  // columns to the side averages other pixel pairs, and on near-duplicate views (real KITTI 06
  // copies) its coarse distance at the even shifts ranked it out of the first neighbours.
  for (int s = -max_shift_; s <= max_shift_; ++s) {
    auto found = hnsw_->searchKnn(Descriptor(query, s).data(), k);
    for (; !found.empty(); found.pop())
      ids.push_back(static_cast<std::uint32_t>(found.top().second));
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

}  // namespace cogmap::localview
