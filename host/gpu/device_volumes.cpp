#include "host/gpu/device_volumes.h"

#include <algorithm>
#include <glm/gtc/matrix_transform.hpp>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <sstream>
#include <thread>
#include <vector>

#include "host/core/error.h"
#include "kernels/shared/sampling.h"

namespace closeup {

bool walk_skips_bricks(const BrickGrid& b) {
  if (b.max.empty()) return false;
  const double count = double(b.max.size());
  if (std::cbrt(count) >= kWalkSkipBricksPerRay) return true;
  const uint16_t top_min = *std::max_element(b.min.begin(), b.min.end());
  return std::any_of(b.max.begin(), b.max.end(), [&](uint16_t m) { return m <= top_min; });
}

CuVolume to_cu_volume(const Volume& v, cl_uint voxel_offset, cl_uint brick_offset, glm::dvec3 origin_mm) {
  CuVolume c{};
  // index = world_to_voxel * (p + origin) for kernel coordinates p, composed
  // in double so the translation keeps its digits.
  const glm::dmat4 m = v.world_to_voxel() * glm::translate(glm::dmat4(1.0), origin_mm);  // glm: m[col][row]
  for (int r = 0; r < 3; ++r)
    c.world_to_index[r] = cu_float4{float(m[0][r]), float(m[1][r]), float(m[2][r]), float(m[3][r])};
  c.dims = cu_int4{v.dims.x, v.dims.y, v.dims.z, 0};
  c.brick_dims = cu_int4{v.bricks.dims.x, v.bricks.dims.y, v.bricks.dims.z, 0};
  c.voxel_offset = voxel_offset;
  c.brick_offset = brick_offset;
  c.value_scale = float(v.value_scale);
  c.value_offset = float(v.value_offset);
  c.min_spacing_mm = float(v.min_spacing());
  c.coarse_offset = CU_NO_COARSE;  // DeviceVolumes sets it where it uploads the coarse level
  c.walk_skips_bricks = walk_skips_bricks(v.bricks) ? 1 : 0;
  return c;
}

namespace {
std::string mib(double bytes) {
  std::ostringstream s;
  s.precision(1);
  s << std::fixed << bytes / (1024.0 * 1024.0) << " MiB";
  return s.str();
}
// The CLOSEUP_DEVICE_MEMORY_BYTES cap (see the header); 0 when unset.
size_t memory_cap() {
  const char* v = std::getenv("CLOSEUP_DEVICE_MEMORY_BYTES");
  if (!v || !*v) return 0;
  char* end = nullptr;
  errno = 0;
  const unsigned long long n = std::strtoull(v, &end, 10);
  if (errno || *end || n == 0 || v[0] == '-')
    throw Error(std::string("CLOSEUP_DEVICE_MEMORY_BYTES '") + v + "' must be a whole number of bytes > 0");
  return size_t(n);
}
}  // namespace

namespace {

// The coarse level of one volume's brick grid: per cell of 4^3 bricks the
// min and max of its bricks (each with its apron), x fastest.
std::vector<uint16_t> coarse_cells(const BrickGrid& b) {
  const int s = CU_COARSE_SHIFT, m = (1 << s) - 1;
  const glm::ivec3 nc((b.dims.x + m) >> s, (b.dims.y + m) >> s, (b.dims.z + m) >> s);
  std::vector<uint16_t> out(size_t(nc.x) * nc.y * nc.z * 2);
  for (size_t i = 0; i < out.size(); i += 2) {
    out[i] = 0xffff;
    out[i + 1] = 0;
  }
  for (int z = 0; z < b.dims.z; ++z)
    for (int y = 0; y < b.dims.y; ++y)
      for (int x = 0; x < b.dims.x; ++x) {
        const size_t bi = (size_t(z) * b.dims.y + y) * b.dims.x + x;
        const size_t ci = 2 * ((size_t(z >> s) * nc.y + (y >> s)) * nc.x + (x >> s));
        out[ci] = std::min(out[ci], b.min[bi]);
        out[ci + 1] = std::max(out[ci + 1], b.max[bi]);
      }
  return out;
}

}  // namespace

DeviceVolumes::DeviceVolumes(ClContext& cl, const std::vector<const Volume*>& volumes, bool coarse) {
  size_t nvox = 0, nbricks = 0;
  if (!volumes.empty()) {
    origin_mm_ = volumes[0]->world_bounds().center();
  }
  for (const Volume* v : volumes) {
    cu_.push_back(to_cu_volume(*v, cl_uint(nvox), cl_uint(nbricks), origin_mm_));
    stored_max_.push_back(v->bricks.max.empty() ? 0.0f : float(*std::max_element(v->bricks.max.begin(), v->bricks.max.end())));
    nvox += v->bricks.min.size() * CU_BRICK_VOXELS;  // bricked, with aprons
    nbricks += v->bricks.min.size();
    if (nvox > std::numeric_limits<cl_uint>::max() - 1)
      throw Error("volumes hold more than 2^32 voxels together; the device pool indexes 32 bits");
  }
  // One spare voxel: a packet's paired loads may touch the element after the last.
  const size_t vox_bytes = (nvox + 1) * sizeof(uint16_t), brick_bytes = nbricks * 2 * sizeof(uint16_t);
  // (The coarse level adds 1/64 of the bricks' bytes: left out of the check.)
  bytes_ = vox_bytes + brick_bytes + cu_.size() * sizeof(CuVolume);
  const DeviceInfo& d = cl.info();
  const size_t cap = memory_cap();
  const size_t global_mem = cap ? std::min<size_t>(cap, d.global_mem) : d.global_mem;
  const size_t max_alloc = cap ? std::min<size_t>(cap, d.max_alloc) : d.max_alloc;
  if (vox_bytes > max_alloc || bytes_ > global_mem) {
    std::string names;
    for (const Volume* v : volumes) names += (names.empty() ? "" : ", ") + v->name;
    throw Error("volumes " + names + " need " + mib(double(bytes_)) + " on the device (largest buffer " +
                mib(double(vox_bytes)) + "); " + d.name + " has " + mib(double(global_mem)) +
                " with a max allocation of " + mib(double(max_alloc)) +
                (cap ? " (capped by CLOSEUP_DEVICE_MEMORY_BYTES=" + std::to_string(cap) + ")" : std::string()));
  }
  // Every voxel of the pool but the spare one is written below (each brick
  // whole), so it is not zero-filled first.
  std::unique_ptr<uint16_t[]> vox(new uint16_t[nvox + 1]);
  vox[nvox] = 0;
  // The coarse cells follow every volume's bricks in the same pool.
  std::vector<std::vector<uint16_t>> coarse_of;
  size_t ncoarse = 0;
  for (size_t i = 0; i < volumes.size(); ++i) {
    coarse_of.push_back(coarse ? coarse_cells(volumes[i]->bricks) : std::vector<uint16_t>{});
    cu_[i].coarse_offset = coarse ? cl_uint(nbricks + ncoarse) : CU_NO_COARSE;
    ncoarse += coarse_of.back().size() / 2;
  }
  std::vector<uint16_t> br((nbricks + ncoarse) * 2 + 2, 0);
  for (size_t i = 0, at = nbricks; i < volumes.size(); ++i) {
    std::copy(coarse_of[i].begin(), coarse_of[i].end(), br.begin() + std::ptrdiff_t(2 * at));
    at += coarse_of[i].size() / 2;
  }
  size_t vo = 0, bo = 0;
  for (const Volume* v : volumes) {
    // Brick by brick, each CU_BRICK_STORED^3 with its high-side apron clamped to the edge
    // (kernels/shared/sampling.h), in slabs of bricks on every core.
    const glm::ivec3 nb = v->bricks.dims;
    uint16_t* dst = vox.get() + vo;
    auto slab = [v, nb, dst](int bz0, int bz1) {
      for (int bz = bz0; bz < bz1; ++bz)
        for (int by = 0; by < nb.y; ++by)
          for (int bx = 0; bx < nb.x; ++bx) {
            uint16_t* brick = dst + size_t((bz * nb.y + by) * nb.x + bx) * CU_BRICK_VOXELS;
            for (int lz = 0; lz < CU_BRICK_STORED; ++lz) {
              const int k = std::min(bz * CU_BRICK + lz, v->dims.z - 1);
              for (int ly = 0; ly < CU_BRICK_STORED; ++ly) {
                const int j = std::min(by * CU_BRICK + ly, v->dims.y - 1);
                const uint16_t* row = &v->stored[v->index(0, j, k)];
                uint16_t* out = brick + (lz * CU_BRICK_STORED + ly) * CU_BRICK_STORED;
                for (int lx = 0; lx < CU_BRICK_STORED; ++lx) out[lx] = row[std::min(bx * CU_BRICK + lx, v->dims.x - 1)];
              }
            }
          }
    };
    const int threads = std::max(1, std::min(nb.z, int(std::thread::hardware_concurrency())));
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(slab, nb.z * t / threads, nb.z * (t + 1) / threads);
    slab(0, nb.z / threads);
    for (std::thread& t : pool) t.join();
    vo += v->bricks.min.size() * CU_BRICK_VOXELS;
    for (size_t i = 0; i < v->bricks.min.size(); ++i) {
      br[2 * (bo + i)] = v->bricks.min[i];
      br[2 * (bo + i) + 1] = v->bricks.max[i];
    }
    bo += v->bricks.min.size();
  }
  voxels_ = cl.buffer(CL_MEM_READ_ONLY, vox_bytes, vox.get());
  bricks_ = cl.buffer(CL_MEM_READ_ONLY, br.size() * sizeof(uint16_t), br.data());
  params_ = cl.buffer(CL_MEM_READ_ONLY, std::max<size_t>(1, cu_.size()) * sizeof(CuVolume), cu_.data());
}

}  // namespace closeup
