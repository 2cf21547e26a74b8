#pragma once
// Seeded procedural noise for synthetic seafloor: lattice gradient noise
// (Perlin's improved form), fractal sums of it, and cellular (Worley) features.
// Every value is a pure function of (x, y) and a 64-bit key, so a terrain can
// be evaluated cell by cell, in any order or thread, with identical results.

#include <cmath>
#include <cstdint>

namespace auvsurvey::terrain::detail {

inline std::uint64_t mix64(std::uint64_t z) {
  // splitmix64's finaliser: a well-tested 64-bit avalanche.
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

inline std::uint64_t lattice_hash(std::int64_t ix, std::int64_t iy, std::uint64_t key) {
  // One avalanche over a multiplicative combination: enough for visual noise.
  return mix64(key + static_cast<std::uint64_t>(ix) * 0x9e3779b97f4a7c15ULL +
               static_cast<std::uint64_t>(iy) * 0xc2b2ae3d27d4eb4fULL);
}

// Uniform in [0, 1) from the top 53 bits.
inline double unit_from_hash(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

inline double fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

// Gradient noise in about [-1, 1], zero at lattice points, unit lattice.
// Eight gradient directions, built without trigonometry so that every
// platform computes the same bits.
inline double gradient_noise(double x, double y, std::uint64_t key) {
  constexpr double d = 0.70710678118654752440;
  static const double gx[8] = {1, -1, 0, 0, d, -d, d, -d};
  static const double gy[8] = {0, 0, 1, -1, d, d, -d, -d};
  const double fx = std::floor(x), fy = std::floor(y);
  const std::int64_t ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  const double tx = x - fx, ty = y - fy;
  auto dot = [&](std::int64_t cx, std::int64_t cy, double dx, double dy) {
    const unsigned g = static_cast<unsigned>(lattice_hash(cx, cy, key) & 7u);
    return gx[g] * dx + gy[g] * dy;
  };
  const double n00 = dot(ix, iy, tx, ty), n10 = dot(ix + 1, iy, tx - 1, ty);
  const double n01 = dot(ix, iy + 1, tx, ty - 1), n11 = dot(ix + 1, iy + 1, tx - 1, ty - 1);
  const double u = fade(tx), v = fade(ty);
  const double a = n00 + u * (n10 - n00), b = n01 + u * (n11 - n01);
  return 1.41421356237309504880 * (a + v * (b - a));
}

// Sum of `octaves` layers of gradient noise, the first at `wavelength`, each
// next one at half the wavelength and `gain` times the amplitude. Each layer
// is shifted and turned by a rational rotation so lattices do not line up.
inline double fractal_noise(double x, double y, double wavelength, int octaves, double gain, std::uint64_t key) {
  double sum = 0.0, amplitude = 1.0, frequency = 1.0 / wavelength;
  for (int o = 0; o < octaves; ++o) {
    const std::uint64_t k = mix64(key + static_cast<std::uint64_t>(o) * 0x632be59bd9b4e019ULL);
    const double ox = unit_from_hash(k) * 4096.0, oy = unit_from_hash(mix64(k)) * 4096.0;
    // Rotation by the 3-4-5 triangle's angle on odd layers.
    const double rx = (o & 1) ? 0.6 * x - 0.8 * y : x, ry = (o & 1) ? 0.8 * x + 0.6 * y : y;
    sum += amplitude * gradient_noise(rx * frequency + ox, ry * frequency + oy, k);
    amplitude *= gain;
    frequency *= 2.0;
  }
  return sum;
}

// Cellular features: one jittered feature point per unit cell. Returns the
// nearest (f1) and second-nearest (f2) distances and the nearest point's hash.
struct Cellular {
  double f1 = 1e9, f2 = 1e9;
  std::uint64_t id = 0;
  double px = 0.0, py = 0.0;  // nearest feature point, in lattice units
};

inline Cellular cellular_noise(double x, double y, std::uint64_t key) {
  Cellular c;
  const std::int64_t ix = static_cast<std::int64_t>(std::floor(x)), iy = static_cast<std::int64_t>(std::floor(y));
  for (std::int64_t dy = -1; dy <= 1; ++dy)
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      const std::uint64_t h = lattice_hash(ix + dx, iy + dy, key);
      const double px = static_cast<double>(ix + dx) + unit_from_hash(h);
      const double py = static_cast<double>(iy + dy) + unit_from_hash(mix64(h));
      const double d = std::hypot(x - px, y - py);
      if (d < c.f1) {
        c.f2 = c.f1;
        c.f1 = d;
        c.id = h;
        c.px = px;
        c.py = py;
      } else if (d < c.f2) {
        c.f2 = d;
      }
    }
  return c;
}

inline double smoothstep(double edge0, double edge1, double x) {
  const double t = std::fmin(1.0, std::fmax(0.0, (x - edge0) / (edge1 - edge0)));
  return t * t * (3.0 - 2.0 * t);
}

}  // namespace auvsurvey::terrain::detail
