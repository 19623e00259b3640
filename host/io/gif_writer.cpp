#include "host/io/gif_writer.h"

#include <gif_lib.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "host/core/error.h"
#include "host/io/file_io.h"

namespace closeup {

namespace {

using Rgb = std::array<uint8_t, 3>;

struct Box {
  size_t begin = 0, end = 0;  // into the samples
  int axis = 0;               // the channel of the widest range
  int range = -1;
};

Box make_box(const std::vector<Rgb>& s, size_t begin, size_t end) {
  Box b{begin, end, 0, -1};
  Rgb lo{255, 255, 255}, hi{0, 0, 0};
  for (size_t i = begin; i < end; ++i)
    for (int c = 0; c < 3; ++c) {
      lo[c] = std::min(lo[c], s[i][c]);
      hi[c] = std::max(hi[c], s[i][c]);
    }
  for (int c = 0; c < 3; ++c)
    if (int(hi[c]) - int(lo[c]) > b.range) {
      b.range = int(hi[c]) - int(lo[c]);
      b.axis = c;
    }
  return b;
}

// The palette index of every colour, at 6 bits a channel: the nearest
// palette entry to the cell's centre.
class InverseMap {
 public:
  explicit InverseMap(const std::vector<Rgb>& palette) : palette_(palette), cell_(1 << 18, -1) {}
  uint8_t operator()(uint8_t r, uint8_t g, uint8_t b) {
    const size_t key = (size_t(r >> 2) << 12) | (size_t(g >> 2) << 6) | size_t(b >> 2);
    int& at = cell_[key];
    if (at < 0) {
      const int cr = (r & ~3) + 2, cg = (g & ~3) + 2, cb = (b & ~3) + 2;
      int best = 0, best_d = std::numeric_limits<int>::max();
      for (size_t k = 0; k < palette_.size(); ++k) {
        const int dr = cr - palette_[k][0], dg = cg - palette_[k][1], db = cb - palette_[k][2];
        const int d = dr * dr + dg * dg + db * db;
        if (d < best_d) {
          best_d = d;
          best = int(k);
        }
      }
      at = best;
    }
    return uint8_t(at);
  }

 private:
  const std::vector<Rgb>& palette_;
  std::vector<int> cell_;
};

void check(int ok, GifFileType* gif, const std::string& path, const char* what) {
  if (ok == GIF_OK) return;
  int err = 0;
  if (gif) EGifCloseFile(gif, &err);
  throw Error(ErrorKind::File, path, std::string(what) + " failed: " + GifErrorString(gif ? gif->Error : err));
}

}  // namespace

std::vector<Rgb> median_cut_palette(const std::vector<std::vector<uint8_t>>& frames, size_t max_samples) {
  size_t total = 0;
  for (const auto& f : frames) total += f.size() / 4;
  const size_t stride = std::max<size_t>(1, total / std::max<size_t>(1, max_samples));
  std::vector<Rgb> s;
  size_t n = 0;
  for (const auto& f : frames)
    for (size_t i = 0; i + 3 < f.size(); i += 4, ++n)
      if (n % stride == 0) s.push_back({f[i], f[i + 1], f[i + 2]});
  std::vector<Box> boxes;
  if (!s.empty()) boxes.push_back(make_box(s, 0, s.size()));
  while (boxes.size() < 256) {
    // Split the box of the widest range (a tie: the most samples) at its median.
    size_t pick = boxes.size();
    for (size_t k = 0; k < boxes.size(); ++k)
      if (boxes[k].range > 0 && boxes[k].end - boxes[k].begin > 1 &&
          (pick == boxes.size() || boxes[k].range > boxes[pick].range ||
           (boxes[k].range == boxes[pick].range &&
            boxes[k].end - boxes[k].begin > boxes[pick].end - boxes[pick].begin)))
        pick = k;
    if (pick == boxes.size()) break;
    const Box b = boxes[pick];
    const size_t mid = b.begin + (b.end - b.begin) / 2;
    std::nth_element(s.begin() + long(b.begin), s.begin() + long(mid), s.begin() + long(b.end),
                     [&](const Rgb& x, const Rgb& y) { return x[b.axis] < y[b.axis]; });
    boxes[pick] = make_box(s, b.begin, mid);
    boxes.push_back(make_box(s, mid, b.end));
  }
  std::vector<Rgb> palette;
  for (const Box& b : boxes) {
    double sum[3] = {0, 0, 0};
    for (size_t i = b.begin; i < b.end; ++i)
      for (int c = 0; c < 3; ++c) sum[c] += s[i][c];
    const double cnt = double(b.end - b.begin);
    palette.push_back({uint8_t(std::lround(sum[0] / cnt)), uint8_t(std::lround(sum[1] / cnt)),
                       uint8_t(std::lround(sum[2] / cnt))});
  }
  if (palette.empty()) palette.push_back({0, 0, 0});
  return palette;
}

void write_gif(const std::string& path, int width, int height, const std::vector<std::vector<uint8_t>>& frames,
               int fps) {
  if (width > 65535 || height > 65535) throw Error(path + ": a GIF is at most 65535 pixels wide and high");
  std::vector<Rgb> palette = median_cut_palette(frames);
  palette.resize(256, Rgb{0, 0, 0});  // a GIF colour table has a power-of-two size
  std::vector<GifColorType> colours(256);
  for (size_t k = 0; k < 256; ++k) colours[k] = {palette[k][0], palette[k][1], palette[k][2]};
  AtomicPath tmp(path);
  int err = 0;
  GifFileType* gif = EGifOpenFileName(tmp.temp().c_str(), false, &err);
  if (!gif) throw Error(ErrorKind::File, path, std::string("cannot write: ") + GifErrorString(err));
  EGifSetGifVersion(gif, true);
  ColorMapObject* map = GifMakeMapObject(256, colours.data());
  const int screen = EGifPutScreenDesc(gif, width, height, 8, 0, map);
  GifFreeMapObject(map);
  check(screen, gif, path, "the screen descriptor");
  // Loop forever (the NETSCAPE2.0 application extension).
  const unsigned char loop[3] = {1, 0, 0};
  check(EGifPutExtensionLeader(gif, APPLICATION_EXT_FUNC_CODE), gif, path, "the loop extension");
  check(EGifPutExtensionBlock(gif, 11, "NETSCAPE2.0"), gif, path, "the loop extension");
  check(EGifPutExtensionBlock(gif, 3, loop), gif, path, "the loop extension");
  check(EGifPutExtensionTrailer(gif), gif, path, "the loop extension");
  GraphicsControlBlock gcb{};
  gcb.DisposalMode = DISPOSE_DO_NOT;
  gcb.DelayTime = std::max(1, int(std::lround(100.0 / fps)));  // hundredths of a second
  gcb.TransparentColor = NO_TRANSPARENT_COLOR;
  GifByteType ext[4];
  EGifGCBToExtension(&gcb, ext);
  InverseMap index(palette);
  std::vector<GifPixelType> line(static_cast<size_t>(width));
  for (const std::vector<uint8_t>& f : frames) {
    check(EGifPutExtension(gif, GRAPHICS_EXT_FUNC_CODE, 4, ext), gif, path, "a frame's control block");
    check(EGifPutImageDesc(gif, 0, 0, width, height, false, nullptr), gif, path, "a frame's descriptor");
    for (int y = 0; y < height; ++y) {
      const uint8_t* row = f.data() + size_t(y) * size_t(width) * 4;
      for (int x = 0; x < width; ++x) line[size_t(x)] = index(row[4 * x], row[4 * x + 1], row[4 * x + 2]);
      check(EGifPutLine(gif, line.data(), width), gif, path, "a frame's pixels");
    }
  }
  if (EGifCloseFile(gif, &err) != GIF_OK) throw Error(ErrorKind::File, path, std::string("write failed: ") + GifErrorString(err));
  tmp.commit();
}

}  // namespace closeup
