#include <interfero/app/phantom.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace interfero::app {

using namespace interfero::scene;  // (the engine's scene types: Volume, Camera, TransferFunction, ...)

namespace {

// splitmix64: small, fast, and the same sequence everywhere.
struct Rng {
  uint64_t s;
  uint64_t next() {
    uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }
  double range(double a, double b) { return a + (b - a) * uniform(); }
};

// Stateless per-voxel noise in [0, 1).
double hash_noise(uint64_t i) {
  Rng r{i * 0x2545f4914f6cdd1dull + 7};
  return r.uniform();
}

double smooth_shell(double signed_dist_vox, double half_width_vox) {
  const double x = signed_dist_vox / half_width_vox;
  return std::exp(-x * x);
}

Volume make_cell(int64_t n) {
  Volume v = make_volume({n, n, n}, VoxelType::U16);
  std::vector<float> f(v.voxel_count(), 0.0f);
  const double h = 0.5 * double(n);  // voxels per normalised unit
  auto idx = [n](int64_t x, int64_t y, int64_t z) { return uint64_t((z * n + y) * n + x); };

  // Cell body and nucleus: ellipsoids in normalised coordinates u in [-1, 1]^3.
  const double cr[3] = {0.86, 0.70, 0.58};
  const double nc[3] = {0.12, -0.05, 0.02}, nr[3] = {0.36, 0.30, 0.27};
  const double nuc[3] = {0.20, -0.10, 0.08}, nucr = 0.09;
  for (int64_t z = 0; z < n; ++z)
    for (int64_t y = 0; y < n; ++y)
      for (int64_t x = 0; x < n; ++x) {
        const double u[3] = {(x + 0.5) / h - 1.0, (y + 0.5) / h - 1.0, (z + 0.5) / h - 1.0};
        // Approximate signed distance (voxels) to the ellipsoid surfaces.
        double qc = 0, qn = 0;
        for (int a = 0; a < 3; ++a) {
          qc += (u[a] / cr[a]) * (u[a] / cr[a]);
          qn += ((u[a] - nc[a]) / nr[a]) * ((u[a] - nc[a]) / nr[a]);
        }
        const double dc = (std::sqrt(qc) - 1.0) * cr[2] * h;
        const double dn = (std::sqrt(qn) - 1.0) * nr[2] * h;
        double val = 0;
        if (dc < 0) val = 0.22;                                   // cytoplasm
        val = std::max(val, 0.75 * smooth_shell(dc, 2.0));        // plasma membrane
        if (dn < 0) val = std::max(val, 0.45 + 0.05 * std::sin(9 * u[0]) * std::cos(7 * u[1]));  // chromatin texture
        val = std::max(val, 0.85 * smooth_shell(dn, 1.0));        // nuclear envelope
        double dd = 0;
        for (int a = 0; a < 3; ++a) dd += (u[a] - nuc[a]) * (u[a] - nuc[a]);
        const double dnuc = (std::sqrt(dd) - nucr) * h;
        if (dnuc < 0) val = std::max(val, 0.92);                  // nucleolus
        f[idx(x, y, z)] = float(val);
      }

  Rng rng{20261213};
  auto inside_cytoplasm = [&](const double* u) {
    double qc = 0, qn = 0;
    for (int a = 0; a < 3; ++a) {
      qc += (u[a] / (cr[a] - 0.06)) * (u[a] / (cr[a] - 0.06));
      qn += ((u[a] - nc[a]) / (nr[a] + 0.04)) * ((u[a] - nc[a]) / (nr[a] + 0.04));
    }
    return qc < 1.0 && qn > 1.0;
  };
  auto splat = [&](const double* u, double radius_vox, double value) {
    const double c[3] = {(u[0] + 1.0) * h - 0.5, (u[1] + 1.0) * h - 0.5, (u[2] + 1.0) * h - 0.5};
    const int r = int(std::ceil(2.0 * radius_vox));
    for (int64_t z = int64_t(c[2]) - r; z <= int64_t(c[2]) + r; ++z)
      for (int64_t y = int64_t(c[1]) - r; y <= int64_t(c[1]) + r; ++y)
        for (int64_t x = int64_t(c[0]) - r; x <= int64_t(c[0]) + r; ++x) {
          if (x < 0 || y < 0 || z < 0 || x >= n || y >= n || z >= n) continue;
          const double d2 = (x - c[0]) * (x - c[0]) + (y - c[1]) * (y - c[1]) + (z - c[2]) * (z - c[2]);
          const double w = value * std::exp(-d2 / (radius_vox * radius_vox));
          float& dst = f[idx(x, y, z)];
          dst = std::max(dst, float(w));
        }
  };

  // Thin filaments: smooth random walks through the cytoplasm, about one voxel thick.
  for (int k = 0; k < 90; ++k) {
    double p[3];
    do {
      for (double& c : p) c = rng.range(-0.8, 0.8);
    } while (!inside_cytoplasm(p));
    double dir[3] = {rng.range(-1, 1), rng.range(-1, 1), rng.range(-1, 1)};
    const double step = 0.4 / h;
    const int steps = int(rng.range(120, 360));
    for (int s = 0; s < steps; ++s) {
      double len = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
      for (int a = 0; a < 3; ++a) p[a] += step * dir[a] / len;
      if (!inside_cytoplasm(p)) break;
      splat(p, 1.2, 0.66);
      if (s % 8 == 0)
        for (double& c : dir) c += rng.range(-0.25, 0.25);
    }
  }
  // Vesicles: small hollow spheres.
  for (int k = 0; k < 30; ++k) {
    double c[3];
    do {
      for (double& x : c) x = rng.range(-0.75, 0.75);
    } while (!inside_cytoplasm(c));
    const double r = rng.range(2.5, 5.0) / h;
    for (int s = 0; s < 220; ++s) {
      // Fibonacci sphere points make an even shell.
      const double t = (s + 0.5) / 220.0, phi = std::acos(1 - 2 * t), th = 2.399963229728653 * s;
      const double q[3] = {c[0] + r * std::sin(phi) * std::cos(th), c[1] + r * std::sin(phi) * std::sin(th),
                           c[2] + r * std::cos(phi)};
      splat(q, 0.7, 0.58);
    }
  }
  // Noise: the specimen is imaged, not drawn.
  auto* out = reinterpret_cast<uint16_t*>(v.data.data());
  for (uint64_t i = 0; i < v.voxel_count(); ++i) {
    const double val = std::clamp(double(f[i]) + 0.05 * (hash_noise(i) - 0.5), 0.0, 1.0);
    out[i] = uint16_t(std::lround(val * 65535.0));
  }
  return v;
}

// A Gaussian blob in normalised coordinates: centre, width sigma, amplitude.
struct Blob {
  double c[3], s, a;
};

double blob_sum(const Blob (&blobs)[4], const double* u) {
  double val = 0;
  for (const auto& b : blobs) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a) d2 += (u[a] - b.c[a]) * (u[a] - b.c[a]);
    val += b.a * std::exp(-d2 / (2 * b.s * b.s));
  }
  return val;
}

Volume make_blobs(int64_t n) {
  Volume v = make_volume({n, n, n}, VoxelType::F32);
  auto* out = reinterpret_cast<float*>(v.data.data());
  const Blob blobs[] = {{{-0.35, -0.30, -0.20}, 0.22, 1.00},
                        {{0.40, -0.10, 0.25}, 0.18, 0.85},
                        {{0.05, 0.40, -0.35}, 0.15, 0.70},
                        {{-0.10, 0.05, 0.40}, 0.12, 0.95}};
  for (int64_t z = 0; z < n; ++z)
    for (int64_t y = 0; y < n; ++y)
      for (int64_t x = 0; x < n; ++x) {
        // Same sampling as the peer's linspace(-1, 1, n): first and last voxel centres at -1 and 1.
        const double u[3] = {n > 1 ? -1.0 + 2.0 * x / (n - 1) : 0.0, n > 1 ? -1.0 + 2.0 * y / (n - 1) : 0.0,
                             n > 1 ? -1.0 + 2.0 * z / (n - 1) : 0.0};
        double val = blob_sum(blobs, u);
        const double r = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        val += 0.6 * std::exp(-((r - 0.75) / 0.04) * ((r - 0.75) / 0.04));
        const uint64_t i = uint64_t((z * n + y) * n + x);
        val += 0.05 * hash_noise(i);
        out[i] = float(std::clamp(val, 0.0, 1.0));
      }
  return v;
}

// Four Gaussian blobs, no noise and no shell: smooth everywhere, for convergence studies.
Volume make_smooth(int64_t n) {
  Volume v = make_volume({n, n, n}, VoxelType::F32);
  auto* out = reinterpret_cast<float*>(v.data.data());
  const Blob blobs[] = {{{-0.35, -0.30, -0.20}, 0.30, 1.00},
                        {{0.40, -0.10, 0.25}, 0.25, 0.85},
                        {{0.05, 0.40, -0.35}, 0.22, 0.70},
                        {{-0.10, 0.05, 0.40}, 0.20, 0.95}};
  for (int64_t z = 0; z < n; ++z)
    for (int64_t y = 0; y < n; ++y)
      for (int64_t x = 0; x < n; ++x) {
        const double u[3] = {(x + 0.5) / (0.5 * n) - 1.0, (y + 0.5) / (0.5 * n) - 1.0, (z + 0.5) / (0.5 * n) - 1.0};
        double val = blob_sum(blobs, u);
        out[uint64_t((z * n + y) * n + x)] = float(val);
      }
  return v;
}

Volume make_ramp(int64_t n) {
  Volume v = make_volume({n, n, n}, VoxelType::F32);
  auto* out = reinterpret_cast<float*>(v.data.data());
  for (int64_t z = 0; z < n; ++z)
    for (int64_t y = 0; y < n; ++y)
      for (int64_t x = 0; x < n; ++x) out[uint64_t((z * n + y) * n + x)] = float((x + 0.5) / double(n));
  return v;
}

// A tomogram of a cell's apical surface: the plasma membrane as a sheet near the bottom with
// microvilli (membrane tubes around a denser actin core) standing on it, packed in a jittered
// hexagonal-ish grid, plus noise. Float32 like a reconstructed tomogram. Per voxel only cheap
// arithmetic, so the method's 1747x1742x221 (2.7 GB) builds in seconds.
Volume make_microvilli(const std::array<int64_t, 3>& d) {
  Volume v = make_volume(d, VoxelType::F32);
  auto* out = reinterpret_cast<float*>(v.data.data());
  const double pitch = 48.0, radius = 15.0, base = 0.18 * double(d[2]);
  const int64_t cells_x = d[0] / int64_t(pitch) + 2;
  // Each microvillus: centre (jittered) and height, from its grid cell.
  auto villus = [&](int64_t cx, int64_t cy, double& x, double& y, double& top) {
    const uint64_t h = uint64_t((cy + 7) * (cells_x + 3) + cx + 11);
    x = (double(cx) + 0.5 + 0.25 * (hash_noise(h * 3) - 0.5)) * pitch + (cy % 2) * 0.5 * pitch;
    y = (double(cy) + 0.5 + 0.25 * (hash_noise(h * 3 + 1) - 0.5)) * pitch;
    top = base + (0.45 + 0.4 * hash_noise(h * 3 + 2)) * (double(d[2]) - base);
  };
  for (int64_t z = 0; z < d[2]; ++z)
    for (int64_t y = 0; y < d[1]; ++y) {
      const int64_t cy0 = int64_t(std::floor(double(y) / pitch));
      for (int64_t x = 0; x < d[0]; ++x) {
        const double px = x + 0.5, py = y + 0.5, pz = z + 0.5;
        // Membrane sheet: a Gaussian bilayer profile around z = base; cytoplasm below it.
        double val = 0.9 * std::exp(-(pz - base) * (pz - base) / 4.0) + (pz < base ? 0.25 : 0.0);
        double best = 1e30, top = 0;
        for (int64_t cy = cy0 - 1; cy <= cy0 + 1; ++cy) {
          const int64_t cx0 = int64_t(std::floor((px - (cy % 2) * 0.5 * pitch) / pitch));
          for (int64_t cx = cx0 - 1; cx <= cx0 + 1; ++cx) {
            double vx, vy, vt;
            villus(cx, cy, vx, vy, vt);
            const double r2 = (px - vx) * (px - vx) + (py - vy) * (py - vy);
            if (r2 < best) best = r2, top = vt;
          }
        }
        if (pz > base && pz < top + radius) {
          // Inside a capped tube: distance to the axis (or to the cap's centre above `top`).
          const double r = pz < top ? std::sqrt(best) : std::sqrt(best + (pz - top) * (pz - top));
          val = std::max(val, 0.9 * std::exp(-(r - radius) * (r - radius) / 4.0));
          if (r < 0.45 * radius) val = std::max(val, 0.45);  // the actin core
          else if (r < radius) val = std::max(val, 0.15);
        }
        const uint64_t i = (uint64_t(z) * uint64_t(d[1]) + uint64_t(y)) * uint64_t(d[0]) + uint64_t(x);
        out[i] = float(std::clamp(val + 0.04 * (hash_noise(i) - 0.5), 0.0, 1.0));
      }
    }
  return v;
}

}  // namespace

std::vector<std::string> phantom_names() { return {"cell", "blobs", "smooth", "ramp", "microvilli"}; }

Result<Volume> make_phantom(const std::string& name, int64_t size) {
  if (size < 2 || size > 1024)
    return input_error(fmt::format("phantom size {} is out of range (2 to 1024 voxels per axis)", size));
  if (name == "microvilli") return make_microvilli({size, size, size});
  if (name == "cell") return make_cell(size);
  if (name == "blobs") return make_blobs(size);
  if (name == "smooth") return make_smooth(size);
  if (name == "ramp") return make_ramp(size);
  return input_error(fmt::format("unknown phantom '{}' (available: cell, blobs, smooth, ramp, microvilli)", name));
}

Result<Volume> make_phantom(const std::string& name, const std::array<int64_t, 3>& dims) {
  for (int a = 0; a < 3; ++a)
    if (dims[a] < 2 || dims[a] > 8192)
      return input_error(fmt::format("phantom dimension {} is out of range (2 to 8192 voxels)", dims[a]));
  if (name == "microvilli") return make_microvilli(dims);
  if (dims[0] == dims[1] && dims[1] == dims[2]) return make_phantom(name, dims[0]);
  return input_error(fmt::format("phantom '{}' is cubic; only microvilli takes three dimensions", name));
}

}  // namespace interfero::app
