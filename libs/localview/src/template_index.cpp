#include "template_index.h"

#include <hnswlib/hnswlib.h>

#include <algorithm>
#include <stdexcept>

namespace cogmap::localview {

TemplateIndex::TemplateIndex(int template_width, int template_height, int max_shift,
                             TemplateIndexOptions o)
    : width_(template_width), height_(template_height), options_(o) {
  margin_ = (max_shift + 1) / 2;
  const int cols = width_ / 2 - 2 * margin_;
  if (cols < 1 || height_ < 2) throw std::invalid_argument("TemplateIndex: template too small");
  space_ = std::make_unique<hnswlib::L2Space>(static_cast<std::size_t>(cols * (height_ / 2)));
  capacity_ = 1024;
  hnsw_ = std::make_unique<hnswlib::HierarchicalNSW<float>>(
      space_.get(), capacity_, static_cast<std::size_t>(o.links),
      static_cast<std::size_t>(o.ef_construction), static_cast<std::size_t>(o.seed));
  hnsw_->setEf(static_cast<std::size_t>(std::max(o.ef_search, o.neighbours)));
}

TemplateIndex::~TemplateIndex() = default;

std::vector<float> TemplateIndex::Descriptor(const ViewTemplate& t, int coarse_shift) const {
  const int cols = width_ / 2 - 2 * margin_, rows = height_ / 2;
  std::vector<float> d;
  d.reserve(static_cast<std::size_t>(cols * rows));
  for (int y = 0; y < rows; ++y) {
    const std::uint8_t* a = t.row(2 * y);
    const std::uint8_t* b = t.row(2 * y + 1);
    for (int c = 0; c < cols; ++c) {
      const int x = 2 * (c + margin_ + coarse_shift);
      d.push_back(0.25f * static_cast<float>(a[x] + a[x + 1] + b[x] + b[x + 1]));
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
  for (int s = -margin_; s <= margin_; ++s) {
    auto found = hnsw_->searchKnn(Descriptor(query, s).data(), k);
    for (; !found.empty(); found.pop())
      ids.push_back(static_cast<std::uint32_t>(found.top().second));
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

}  // namespace cogmap::localview
