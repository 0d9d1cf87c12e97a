#include "synth/scene.hpp"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>

#include "synth/random.hpp"

namespace interpslam {

namespace {

// In-plane axes: vertical faces use (other horizontal axis, y); horizontal faces use (x, z).
void inPlaneAxes(int axis, int& u, int& v) {
  if (axis == 0) {
    u = 2;
    v = 1;
  } else if (axis == 2) {
    u = 0;
    v = 1;
  } else {
    u = 0;
    v = 2;
  }
}

// Per-face shading from a fixed light direction (from above), so that box edges show.
float faceShade(int axis, int facing) {
  static const Eigen::Vector3d light = Eigen::Vector3d(0.35, -0.85, 0.4).normalized();
  return static_cast<float>(0.75 + 0.25 * light[axis] * facing);
}

std::vector<Texture> generateBank(std::uint64_t seed, int count, int size, TextureStyle style, std::uint64_t salt) {
  std::vector<Texture> bank(count);
  tbb::parallel_for(0, count, [&](int i) {
    bank[i] = generateTexture(mixSeed(mixSeed(seed, salt), static_cast<std::uint64_t>(i)), size, style);
  });
  return bank;
}

}  // namespace

std::array<Eigen::Vector3d, 4> Quad::corners() const {
  std::array<Eigen::Vector3d, 4> c;
  const double us[4] = {uMin, uMax, uMax, uMin};
  const double vs[4] = {vMin, vMin, vMax, vMax};
  for (int k = 0; k < 4; ++k) {
    c[k][axis] = plane;
    c[k][uAxis] = us[k];
    c[k][vAxis] = vs[k];
  }
  return c;
}

bool Quad::contains(const Eigen::Vector3d& p, double tol) const {
  return std::abs(p[axis] - plane) <= tol && p[uAxis] >= uMin - tol && p[uAxis] <= uMax + tol &&
         p[vAxis] >= vMin - tol && p[vAxis] <= vMax + tol;
}

cv::Vec3f Sky::colour(const Eigen::Vector3d& dir) const {
  if (!enabled) return background;
  double elev = -dir.y() / dir.norm();  // y is down
  float s = static_cast<float>(std::sqrt(std::clamp(elev, 0.0, 1.0)));
  return horizon + (zenith - horizon) * s;
}

std::optional<RayHit> Scene::raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const {
  std::optional<RayHit> best;
  for (std::size_t i = 0; i < quads.size(); ++i) {
    const Quad& q = quads[i];
    double d = dir[q.axis];
    if (d * q.facing >= 0) continue;  // parallel or seen from behind
    double t = (q.plane - origin[q.axis]) / d;
    if (t <= 1e-9 || (best && t >= best->t)) continue;
    double pu = origin[q.uAxis] + t * dir[q.uAxis];
    double pv = origin[q.vAxis] + t * dir[q.vAxis];
    if (pu < q.uMin || pu > q.uMax || pv < q.vMin || pv > q.vMax) continue;
    best = RayHit{t, static_cast<int>(i), origin + t * dir};
  }
  return best;
}

bool Scene::onSurface(const Eigen::Vector3d& p, double tol) const {
  return std::any_of(quads.begin(), quads.end(), [&](const Quad& q) { return q.contains(p, tol); });
}

void addPatchedRect(Scene& scene, SynthRandom& rng, const SurfaceStyle& style, int axis, double plane, int facing,
                    double uMin, double uMax, double vMin, double vMax) {
  int ua, va;
  inPlaneAxes(axis, ua, va);
  const int nu = std::max(1, static_cast<int>(std::lround((uMax - uMin) / style.patchSize)));
  const int nv = std::max(1, static_cast<int>(std::lround((vMax - vMin) / style.patchSize)));
  const float shade = faceShade(axis, facing);
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      Quad q;
      q.axis = axis;
      q.plane = plane;
      q.facing = facing;
      q.uAxis = ua;
      q.vAxis = va;
      q.uMin = uMin + (uMax - uMin) * i / nu;
      q.uMax = i + 1 == nu ? uMax : uMin + (uMax - uMin) * (i + 1) / nu;
      q.vMin = vMin + (vMax - vMin) * j / nv;
      q.vMax = j + 1 == nv ? vMax : vMin + (vMax - vMin) * (j + 1) / nv;
      Material& m = q.material;
      m.texture = style.firstTexture + rng.uniformInt(0, style.textureCount - 1);
      m.texelsPerMetre = static_cast<float>(style.texelsPerMetre * rng.uniform(0.75, 1.25));
      m.offsetU = static_cast<float>(rng.uniform(0, 4096));
      m.offsetV = static_cast<float>(rng.uniform(0, 4096));
      m.swapUV = rng.chance(0.5);
      for (int k = 0; k < 3; ++k) m.tint[k] = shade * static_cast<float>(rng.uniform(0.85, 1.15));
      m.macroTexelsPerMetre = static_cast<float>(style.macroTexelsPerMetre);
      m.macroOffsetU = static_cast<float>(rng.uniform(0, 4096));
      m.macroOffsetV = static_cast<float>(rng.uniform(0, 4096));
      m.macroStrength = style.macroStrength;
      scene.quads.push_back(q);
    }
}

void addBox(Scene& scene, SynthRandom& rng, const SurfaceStyle& style, const Eigen::Vector3d& lo,
            const Eigen::Vector3d& hi, bool skipBottom) {
  for (int axis = 0; axis < 3; ++axis)
    for (int facing : {-1, 1}) {
      if (skipBottom && axis == 1 && facing == 1) continue;
      int ua, va;
      inPlaneAxes(axis, ua, va);
      addPatchedRect(scene, rng, style, axis, facing > 0 ? hi[axis] : lo[axis], facing, lo[ua], hi[ua], lo[va],
                     hi[va]);
    }
}

Scene buildRoomScene(std::uint64_t seed, const RoomLayout& L) {
  Scene scene;
  constexpr int kTextures = 20;
  scene.textures = generateBank(seed, kTextures, 512, L.textures, 1);
  scene.macro = generateMacroTexture(mixSeed(seed, 99), 256);
  scene.sky.enabled = false;
  SynthRandom rng(mixSeed(seed, 7));

  SurfaceStyle walls{1.6, 220.0, 0, 14, 256.0 / 14.0, 0.35f};
  SurfaceStyle floors{1.8, 200.0, 14, 6, 256.0 / 14.0, 0.35f};
  SurfaceStyle furniture{0.9, 260.0, 0, kTextures, 256.0 / 9.0, 0.25f};
  // the room seen from inside: every surface faces inwards
  addPatchedRect(scene, rng, floors, 1, L.floorY, -1, L.xMin, L.xMax, L.zMin, L.zMax);
  addPatchedRect(scene, rng, floors, 1, L.ceilingY, +1, L.xMin, L.xMax, L.zMin, L.zMax);
  addPatchedRect(scene, rng, walls, 0, L.xMin, +1, L.zMin, L.zMax, L.ceilingY, L.floorY);
  addPatchedRect(scene, rng, walls, 0, L.xMax, -1, L.zMin, L.zMax, L.ceilingY, L.floorY);
  addPatchedRect(scene, rng, walls, 2, L.zMin, +1, L.xMin, L.xMax, L.ceilingY, L.floorY);
  addPatchedRect(scene, rng, walls, 2, L.zMax, -1, L.xMin, L.xMax, L.ceilingY, L.floorY);

  // furniture along the four walls; the side walls' runs stop short of the corners
  const double height = L.floorY - L.ceilingY;
  for (int wall = 0; wall < 4; ++wall) {
    const bool alongX = wall < 2;  // walls at z = zMin / zMax run along x
    const double from = alongX ? L.xMin : L.zMin + L.furnitureDepth;
    const double to = alongX ? L.xMax : L.zMax - L.furnitureDepth;
    double pos = from + rng.uniform(0.0, 0.3);
    while (pos < to - 0.3) {
      double width = std::min(rng.uniform(0.4, 1.4), to - pos);
      if (rng.chance(0.8)) {
        double depth = rng.uniform(0.3, L.furnitureDepth);
        double h = rng.chance(0.3) ? rng.uniform(1.4, std::min(2.3, height - 0.2)) : rng.uniform(0.35, 1.1);
        Eigen::Vector3d lo, hi;
        lo.y() = L.floorY - h;
        hi.y() = L.floorY;
        double wallCoord;
        if (alongX) {
          lo.x() = pos;
          hi.x() = pos + width;
          wallCoord = wall == 0 ? L.zMin : L.zMax;
          lo.z() = wall == 0 ? wallCoord : wallCoord - depth;
          hi.z() = wall == 0 ? wallCoord + depth : wallCoord;
        } else {
          lo.z() = pos;
          hi.z() = pos + width;
          wallCoord = wall == 2 ? L.xMin : L.xMax;
          lo.x() = wall == 2 ? wallCoord : wallCoord - depth;
          hi.x() = wall == 2 ? wallCoord + depth : wallCoord;
        }
        addBox(scene, rng, furniture, lo, hi);
        // something standing on top (books, a lamp base)
        if (h < 1.2 && rng.chance(0.6)) {
          Eigen::Vector3d size(rng.uniform(0.1, 0.35), rng.uniform(0.08, 0.35), rng.uniform(0.1, 0.35));
          Eigen::Vector3d c(rng.uniform(lo.x() + size.x(), hi.x() - size.x()), 0.0,
                            rng.uniform(lo.z() + size.z(), hi.z() - size.z()));
          if (hi.x() - lo.x() > 2 * size.x() && hi.z() - lo.z() > 2 * size.z())
            addBox(scene, rng, furniture, Eigen::Vector3d(c.x() - size.x() / 2, lo.y() - size.y(), c.z() - size.z() / 2),
                   Eigen::Vector3d(c.x() + size.x() / 2, lo.y(), c.z() + size.z() / 2));
        }
      } else if (rng.chance(0.7)) {
        // a picture on the wall: a thin box
        double h = rng.uniform(0.3, 0.8), top = L.floorY - rng.uniform(1.5, 2.5);
        Eigen::Vector3d lo, hi;
        lo.y() = top;
        hi.y() = std::min(top + h, L.floorY - 0.2);
        double w0 = pos + 0.05, w1 = pos + width - 0.05;
        if (alongX) {
          lo.x() = w0;
          hi.x() = w1;
          lo.z() = wall == 0 ? L.zMin : L.zMax - 0.03;
          hi.z() = wall == 0 ? L.zMin + 0.03 : L.zMax;
        } else {
          lo.z() = w0;
          hi.z() = w1;
          lo.x() = wall == 2 ? L.xMin : L.xMax - 0.03;
          hi.x() = wall == 2 ? L.xMin + 0.03 : L.xMax;
        }
        addBox(scene, rng, furniture, lo, hi, false);
      }
      pos += width + rng.uniform(0.05, 0.5);
    }
  }
  return scene;
}

namespace {

struct Building {
  double x0, x1, z0, z1;        // footprint
  std::size_t first, end;       // its quads in Scene::quads
};

// The quad turned half way round about the vertical line x = cx, z = cz, looking the same.
Quad turnedHalfway(const Quad& q, double cx, double cz) {
  Quad t = q;
  const double centre[3] = {cx, 0.0, cz};
  if (q.axis != 1) {
    t.plane = 2 * centre[q.axis] - q.plane;
    t.facing = -q.facing;
  }
  auto turnAxis = [&](int axis, double& lo, double& hi, bool& flip, float& offset, float& macroOffset) {
    if (axis == 1) return;  // vertical: unchanged
    const double c = centre[axis], sign = flip ? -1.0 : 1.0;
    const double l = 2 * c - hi, h = 2 * c - lo;
    lo = l;
    hi = h;
    // texture coordinate (sign * u) * texelsPerMetre + offset, with u -> 2c - u and the sign flipped
    offset += static_cast<float>(2 * c * sign * t.material.texelsPerMetre);
    macroOffset += static_cast<float>(2 * c * sign * t.material.macroTexelsPerMetre);
    flip = !flip;
  };
  turnAxis(q.uAxis, t.uMin, t.uMax, t.material.flipU, t.material.offsetU, t.material.macroOffsetU);
  turnAxis(q.vAxis, t.vMin, t.vMax, t.material.flipV, t.material.offsetV, t.material.macroOffsetV);
  return t;
}

// StreetLayout::repeatZ: the buildings along x = roadX[1] near z = 0, turned half way round about
// the block's centre onto the street x = roadX[3], replacing what stood there.
void repeatFacades(Scene& scene, const std::vector<Building>& buildings, const StreetLayout& L) {
  const double road = L.roadX[1], cx = L.roadX[2], cz = L.roadZ[2], hw = L.roadHalfWidth;
  std::vector<Building> sources;
  for (const Building& b : buildings) {
    const double gap = std::max(b.x0 - (road + hw), (road - hw) - b.x1);  // from the road's edge
    if (gap < 5.0 && std::abs(0.5 * (b.z0 + b.z1)) < L.repeatZ) sources.push_back(b);
  }
  std::vector<char> drop(scene.quads.size(), 0);
  for (const Building& b : buildings)
    for (const Building& s : sources) {
      const double x0 = 2 * cx - s.x1, x1 = 2 * cx - s.x0, z0 = 2 * cz - s.z1, z1 = 2 * cz - s.z0;
      if (b.x0 < x1 + 1 && b.x1 > x0 - 1 && b.z0 < z1 + 1 && b.z1 > z0 - 1)
        std::fill(drop.begin() + static_cast<std::ptrdiff_t>(b.first), drop.begin() + static_cast<std::ptrdiff_t>(b.end), 1);
    }
  std::vector<Quad> kept;
  for (std::size_t i = 0; i < scene.quads.size(); ++i)
    if (!drop[i]) kept.push_back(scene.quads[i]);
  for (const Building& s : sources)
    for (std::size_t i = s.first; i < s.end; ++i) kept.push_back(turnedHalfway(scene.quads[i], cx, cz));
  scene.quads = std::move(kept);
}

}  // namespace

Scene buildStreetScene(std::uint64_t seed, const StreetLayout& L) {
  Scene scene;
  std::vector<Building> buildings;
  constexpr int kFacades = 16, kGround = 8;
  auto facades = generateBank(seed, kFacades, 512, TextureStyle::Colourful, 2);
  auto ground = generateBank(seed, kGround, 512, TextureStyle::Muted, 3);
  scene.textures = std::move(facades);
  for (auto& t : ground) scene.textures.push_back(std::move(t));
  scene.macro = generateMacroTexture(mixSeed(seed, 98), 256);
  scene.sky.enabled = true;
  SynthRandom rng(mixSeed(seed, 11));

  SurfaceStyle facadeStyle{7.0, 60.0, 0, kFacades, 256.0 / 120.0, 0.4f};
  SurfaceStyle groundStyle{12.0, 70.0, kFacades, kGround, 256.0 / 150.0, 0.4f};
  addPatchedRect(scene, rng, groundStyle, 1, L.groundY, -1, L.minX, L.maxX, L.minZ, L.maxZ);

  // cells of the street grid, including the border strips out to the edge of the area
  auto cells = [](std::vector<double> lines, double lo, double hi) {
    std::sort(lines.begin(), lines.end());
    std::vector<std::pair<double, double>> out;  // (from, to), with flags encoded by +-inf roads
    double prev = lo;
    for (double l : lines) {
      out.push_back({prev, l});
      prev = l;
    }
    out.push_back({prev, hi});
    return out;
  };
  const auto xs = cells(L.roadX, L.minX, L.maxX);
  const auto zs = cells(L.roadZ, L.minZ, L.maxZ);
  const double hw = L.roadHalfWidth;
  for (std::size_t i = 0; i < xs.size(); ++i)
    for (std::size_t j = 0; j < zs.size(); ++j) {
      // lots stop hw short of a road; at the area border they stop 2 m short of the edge
      double x0 = xs[i].first + (i == 0 ? 2.0 : hw), x1 = xs[i].second - (i + 1 == xs.size() ? 2.0 : hw);
      double z0 = zs[j].first + (j == 0 ? 2.0 : hw), z1 = zs[j].second - (j + 1 == zs.size() ? 2.0 : hw);
      if (x1 - x0 < 4 || z1 - z0 < 4) continue;
      int nx = std::max(1, static_cast<int>(std::lround((x1 - x0) / rng.uniform(14, 30))));
      int nz = std::max(1, static_cast<int>(std::lround((z1 - z0) / rng.uniform(14, 30))));
      for (int a = 0; a < nx; ++a)
        for (int b = 0; b < nz; ++b) {
          if (rng.chance(0.08)) continue;  // an empty lot now and then
          double bx0 = x0 + (x1 - x0) * a / nx, bx1 = x0 + (x1 - x0) * (a + 1) / nx;
          double bz0 = z0 + (z1 - z0) * b / nz, bz1 = z0 + (z1 - z0) * (b + 1) / nz;
          // gaps between neighbours, never moving a facade closer to the road
          if (a > 0) bx0 += rng.uniform(0.0, 2.5);
          if (a + 1 < nx) bx1 -= rng.uniform(0.0, 2.5);
          if (b > 0) bz0 += rng.uniform(0.0, 2.5);
          if (b + 1 < nz) bz1 -= rng.uniform(0.0, 2.5);
          bx0 += rng.chance(0.3) ? rng.uniform(0.0, 2.0) : 0.0;
          bz1 -= rng.chance(0.3) ? rng.uniform(0.0, 2.0) : 0.0;
          if (bx1 - bx0 < 2 || bz1 - bz0 < 2) continue;
          double h = rng.chance(0.2) ? rng.uniform(20, 40) : rng.uniform(6, 20);
          const std::size_t first = scene.quads.size();
          addBox(scene, rng, facadeStyle, Eigen::Vector3d(bx0, L.groundY - h, bz0), Eigen::Vector3d(bx1, L.groundY, bz1));
          buildings.push_back({bx0, bx1, bz0, bz1, first, scene.quads.size()});
        }
    }
  if (L.repeatZ > 0) repeatFacades(scene, buildings, L);
  return scene;
}

}  // namespace interpslam
