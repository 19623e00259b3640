#include "host/gpu/closeup_atlas.h"

#include <algorithm>
#include <vector>

namespace closeup {

namespace {
constexpr size_t kFloat4 = 4 * sizeof(float);
constexpr size_t npos = size_t(-1);
}  // namespace

void CloseupAtlas::begin_frame(size_t frame_pixels) {
  ++frame_;
  const size_t want = 2 * frame_pixels;
  // Grown to twice the frame's closeups; shrunk (keeping the most recent
  // images that fit) only once it holds more than twice that again, so a
  // closeup removed and added back does not drop every image.
  if (!buffer_.get() || want > capacity_ || capacity_ > 2 * want) reallocate(want);
}

const CloseupAtlas::Slot* CloseupAtlas::find(const std::string& key) {
  auto it = slots_.find(key);
  if (it == slots_.end()) return nullptr;
  it->second.last_used = frame_;
  return &it->second;
}

size_t CloseupAtlas::used() const {
  size_t n = 0;
  for (const auto& [k, s] : slots_) n += size_t(s.width) * s.height;
  return n;
}

size_t CloseupAtlas::find_gap(size_t n) const {
  std::vector<std::pair<size_t, size_t>> taken;  // [offset, end)
  for (const auto& [k, s] : slots_) taken.push_back({s.offset, s.offset + size_t(s.width) * s.height});
  std::sort(taken.begin(), taken.end());
  size_t at = 0;
  for (const auto& [b, e] : taken) {
    if (b >= at + n) return at;
    at = std::max(at, e);
  }
  return at + n <= capacity_ ? at : npos;
}

const CloseupAtlas::Slot* CloseupAtlas::reserve(const std::string& key, int w, int h) {
  slots_.erase(key);
  const size_t n = size_t(std::max(0, w)) * size_t(std::max(0, h));
  if (w <= 0 || h <= 0 || n > capacity_) return nullptr;
  size_t at = find_gap(n);
  while (at == npos) {
    // Evict the least recently used image that this frame does not show.
    auto lru = slots_.end();
    for (auto it = slots_.begin(); it != slots_.end(); ++it)
      if (it->second.last_used < frame_ && (lru == slots_.end() || it->second.last_used < lru->second.last_used))
        lru = it;
    if (lru == slots_.end()) return nullptr;
    slots_.erase(lru);
    at = find_gap(n);
  }
  return &(slots_[key] = Slot{at, w, h, frame_});
}

void CloseupAtlas::reallocate(size_t capacity) {
  ClMem next = cl_.buffer(CL_MEM_READ_WRITE, std::max<size_t>(1, capacity) * kFloat4);
  // The most recently used images first, packed from the start.
  std::vector<std::pair<std::string, Slot>> keep(slots_.begin(), slots_.end());
  std::sort(keep.begin(), keep.end(), [](const auto& a, const auto& b) { return a.second.last_used > b.second.last_used; });
  std::map<std::string, Slot> moved;
  size_t at = 0;
  for (const auto& [k, s] : keep) {
    const size_t n = size_t(s.width) * s.height;
    if (at + n > capacity) continue;
    CLOSEUP_CL(clEnqueueCopyBuffer(cl_.queue(), buffer_.get(), next.get(), s.offset * kFloat4, at * kFloat4,
                                   n * kFloat4, 0, nullptr, nullptr));
    Slot m = s;
    m.offset = at;
    moved[k] = m;
    at += n;
  }
  buffer_ = std::move(next);
  capacity_ = capacity;
  slots_ = std::move(moved);
}

}  // namespace closeup
