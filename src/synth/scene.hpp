#pragma once
// Synthetic scenes: axis-aligned textured rectangles ("quads": walls, floors, box faces, ground
// patches) plus a sky. World convention for every scene: y points DOWN (gravity is +y), x and z are
// horizontal, so a camera with identity rotation (x right, y down, z forward) looks horizontally
// along +z. Surfaces are one-sided (seen only from the side their normal points to).
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "synth/texture.hpp"

namespace interpslam {

// How a quad is coloured: texture coordinates are (world u, world v) * texelsPerMetre + offset
// (u and v swapped when swapUV); the texel colour is multiplied by `tint` (which includes the
// per-face shading) and by a slowly varying brightness from the macro texture.
struct Material {
  int texture = 0;
  float texelsPerMetre = 100.0f;
  float offsetU = 0.0f, offsetV = 0.0f;
  bool swapUV = false;
  cv::Vec3f tint{1.0f, 1.0f, 1.0f};
  float macroTexelsPerMetre = 10.0f;  // scale of the brightness modulation
  float macroOffsetU = 0.0f, macroOffsetV = 0.0f;
  float macroStrength = 0.35f;  // 0: none; brightness factor is 1 + strength * (macro - 0.5) * 2
  // the world coordinate along u (v) enters negated: a copy of a quad turned half way round keeps
  // its look (buildStreetScene's repeated facades)
  bool flipU = false, flipV = false;
};

struct Quad {
  int axis = 0;        // normal axis: 0 = x, 1 = y, 2 = z
  double plane = 0.0;  // coordinate along the normal axis
  int facing = 1;      // +1: the visible side is +axis, -1: the visible side is -axis
  int uAxis = 1, vAxis = 2;
  double uMin = 0, uMax = 1, vMin = 0, vMax = 1;
  Material material;

  Eigen::Vector3d normal() const {
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    n[axis] = facing;
    return n;
  }
  std::array<Eigen::Vector3d, 4> corners() const;
  // Whether a point (on the plane, within tol) lies inside the rectangle.
  bool contains(const Eigen::Vector3d& p, double tol) const;
};

struct RayHit {
  double t = 0.0;  // ray parameter: point = origin + t * dir
  int quad = -1;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

struct Sky {
  bool enabled = false;                   // false: rays that hit nothing are `background`
  cv::Vec3f horizon{235, 215, 200};       // BGR
  cv::Vec3f zenith{200, 130, 70};         // BGR
  cv::Vec3f background{0, 0, 0};
  // Colour for a ray direction (world frame, y down).
  cv::Vec3f colour(const Eigen::Vector3d& dir) const;
};

struct Scene {
  std::vector<Quad> quads;
  std::vector<Texture> textures;
  Texture macro;  // brightness modulation (grey)
  Sky sky;

  // Brute-force ray cast over all quads (for tests and checks; the renderer culls per frame).
  std::optional<RayHit> raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const;
  // Whether the point lies on some quad (within tol metres).
  bool onSurface(const Eigen::Vector3d& p, double tol = 1e-4) const;
};

// How a family of surfaces is textured: rectangles are split into patches of about patchSize
// metres, each with its own texture (from firstTexture .. firstTexture + textureCount - 1),
// offset, orientation and scale (texelsPerMetre +-25 %), so that a large surface shows no
// short-period repetition.
struct SurfaceStyle {
  double patchSize = 2.0;
  double texelsPerMetre = 200.0;
  int firstTexture = 0, textureCount = 1;
  double macroTexelsPerMetre = 20.0;
  float macroStrength = 0.35f;
};

class SynthRandom;
// Adds an axis-aligned rectangle (normal along `axis`, at coordinate `plane`, visible from the
// `facing` side) spanning [uMin, uMax] x [vMin, vMax] on the in-plane axes (for vertical faces u
// is the horizontal axis and v is y; for horizontal faces u = x, v = z).
void addPatchedRect(Scene& scene, SynthRandom& rng, const SurfaceStyle& style, int axis, double plane, int facing,
                    double uMin, double uMax, double vMin, double vMax);
// A solid box [lo, hi] with faces pointing outwards; the bottom face (+y side) is left out when
// skipBottom (boxes standing on a floor).
void addBox(Scene& scene, SynthRandom& rng, const SurfaceStyle& style, const Eigen::Vector3d& lo,
            const Eigen::Vector3d& hi, bool skipBottom = true);

// The room: x in [-3, 3], z in [-2.5, 2.5], floor at y = 0, ceiling at y = -3 (6 x 5 x 3 m), with
// textured walls, floor and ceiling and furniture-like boxes standing along the walls (their front
// faces at most 0.9 m from a wall, so the central 3.2 x 3.2 m is free).
struct RoomLayout {
  double xMin = -3.0, xMax = 3.0, zMin = -2.5, zMax = 2.5, floorY = 0.0, ceilingY = -3.0;
  double furnitureDepth = 0.9;  // furniture stays within this distance of the walls
  TextureStyle textures = TextureStyle::Colourful;  // of every surface (Plain: painted walls, sparse shapes)
};
Scene buildRoomScene(std::uint64_t seed, const RoomLayout& layout = {});

// The city: a grid of streets (centre lines roadX / roadZ, half width roadHalfWidth) on a ground
// plane at y = groundY, building blocks between the streets, a sky gradient above. The area spans
// [minX, maxX] x [minZ, maxZ].
struct StreetLayout {
  std::vector<double> roadX, roadZ;
  double roadHalfWidth = 8.0;
  double groundY = 1.65;
  double minX = -100, maxX = 100, minZ = -100, maxZ = 100;
  // Repeated facades (a false-loop trap): the buildings along the street x = roadX[1] whose
  // middles lie within repeatZ of z = 0 are copied, turned half way round about the block's centre
  // (roadX[2], roadZ[2]), onto the opposite street x = roadX[3], replacing the buildings there: a
  // camera driving that street sees the same facades, in the same order, in a different place with
  // different surroundings. Textures, patches and shading are copied exactly. 0: none.
  double repeatZ = 0.0;
};
Scene buildStreetScene(std::uint64_t seed, const StreetLayout& layout);

}  // namespace interpslam
