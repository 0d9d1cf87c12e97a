#include "synth/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace interpslam {

namespace {

constexpr int kTile = 16;
constexpr double kNear = 1e-3;

// Clips a convex polygon (camera frame) to z >= kNear (Sutherland-Hodgman against one plane).
std::vector<Eigen::Vector3d> clipNear(const std::array<Eigen::Vector3d, 4>& in) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(6);
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d& a = in[i];
    const Eigen::Vector3d& b = in[(i + 1) % 4];
    bool ina = a.z() >= kNear, inb = b.z() >= kNear;
    if (ina) out.push_back(a);
    if (ina != inb) {
      double s = (kNear - a.z()) / (b.z() - a.z());
      out.push_back(a + s * (b - a));
    }
  }
  return out;
}

}  // namespace

void Renderer::render(const SE3& T_wc, const PinholeCamera& cam, cv::Mat* colour, cv::Mat* depth) const {
  renderRows(std::vector<SE3>{T_wc}, cam, colour, depth);
}

void Renderer::render(const std::vector<SE3>& rowPoses, const PinholeCamera& cam, cv::Mat* colour, cv::Mat* depth) const {
  if (rowPoses.size() != 1 && rowPoses.size() != static_cast<std::size_t>(cam.height))
    throw std::invalid_argument("Renderer::render: one pose, or one per image row");
  renderRows(rowPoses, cam, colour, depth);
}

void Renderer::renderRows(const std::vector<SE3>& rowPoses, const PinholeCamera& cam, cv::Mat* colour,
                          cv::Mat* depth) const {
  const Scene& scene = *scene_;
  const int W = cam.width, H = cam.height;
  if (colour) colour->create(H, W, CV_32FC3);
  if (depth) depth->create(H, W, CV_32F);
  const int ntx = (W + kTile - 1) / kTile, nty = (H + kTile - 1) / kTile;
  auto poseOfRow = [&](int y) -> const SE3& { return rowPoses.size() == 1 ? rowPoses[0] : rowPoses[y]; };

  // bin the quads that can be seen into tiles: with a pose per row (a rolling shutter), the union
  // of the bins from the first, middle and last rows' poses, one tile wider on every side
  std::vector<std::vector<int>> tiles(static_cast<std::size_t>(ntx) * nty);
  const bool perRow = rowPoses.size() > 1;
  const int margin = perRow ? 1 : 0;
  std::vector<int> binRows = perRow ? std::vector<int>{0, H / 2, H - 1} : std::vector<int>{0};
  for (std::size_t qi = 0; qi < scene.quads.size(); ++qi) {
   for (int by = 0; by < static_cast<int>(binRows.size()); ++by) {
    const SE3& T_wc = poseOfRow(binRows[by]);
    const Eigen::Matrix3d& R = T_wc.R;
    const Eigen::Vector3d& o = T_wc.t;
    const Eigen::Matrix3d Rt = R.transpose();
    const Quad& q = scene.quads[qi];
    if ((o[q.axis] - q.plane) * q.facing <= 0) continue;  // camera behind the visible side
    auto cw = q.corners();
    std::array<Eigen::Vector3d, 4> cc;
    for (int k = 0; k < 4; ++k) cc[k] = Rt * (cw[k] - o);
    auto poly = clipNear(cc);
    if (poly.size() < 3) continue;
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    for (const auto& p : poly) {
      double u = cam.fx * p.x() / p.z() + cam.cx, v = cam.fy * p.y() / p.z() + cam.cy;
      umin = std::min(umin, u);
      umax = std::max(umax, u);
      vmin = std::min(vmin, v);
      vmax = std::max(vmax, v);
    }
    if (umax < -1 || vmax < -1 || umin > W || vmin > H) continue;
    int tx0 = std::max(0, static_cast<int>(std::floor((umin - 1) / kTile)) - margin);
    int tx1 = std::min(ntx - 1, static_cast<int>(std::floor((umax + 1) / kTile)) + margin);
    int ty0 = std::max(0, static_cast<int>(std::floor((vmin - 1) / kTile)) - margin);
    int ty1 = std::min(nty - 1, static_cast<int>(std::floor((vmax + 1) / kTile)) + margin);
    for (int ty = ty0; ty <= ty1; ++ty)
      for (int tx = tx0; tx <= tx1; ++tx) {
        std::vector<int>& bin = tiles[static_cast<std::size_t>(ty) * ntx + tx];
        if (bin.empty() || bin.back() != static_cast<int>(qi)) bin.push_back(static_cast<int>(qi));
      }
   }
  }

  const double f = 0.5 * (cam.fx + cam.fy);

  tbb::parallel_for(tbb::blocked_range<int>(0, nty), [&](const tbb::blocked_range<int>& range) {
    for (int ty = range.begin(); ty != range.end(); ++ty) {
      const int y0 = ty * kTile, y1 = std::min(H, y0 + kTile);
      for (int tx = 0; tx < ntx; ++tx) {
        const std::vector<int>& cand = tiles[static_cast<std::size_t>(ty) * ntx + tx];
        const int x0 = tx * kTile, x1 = std::min(W, x0 + kTile);
        for (int y = y0; y < y1; ++y) {
          const SE3& T_wc = poseOfRow(y);
          const Eigen::Matrix3d& R = T_wc.R;
          const Eigen::Vector3d& o = T_wc.t;
          const Eigen::Vector3d rx = R.col(0) / cam.fx, ry = R.col(1) / cam.fy, rz = R.col(2);
          cv::Vec3f* crow = colour ? colour->ptr<cv::Vec3f>(y) : nullptr;
          float* drow = depth ? depth->ptr<float>(y) : nullptr;
          const Eigen::Vector3d rowDir = rz + (y - cam.cy) * ry;
          for (int x = x0; x < x1; ++x) {
            // ray direction with camera-frame z = 1: the ray parameter is the depth
            const Eigen::Vector3d d = rowDir + (x - cam.cx) * rx;
            double best = 1e300;
            int bestQ = -1;
            for (int qi : cand) {
              const Quad& q = scene.quads[qi];
              const double da = d[q.axis];
              if (da * q.facing >= 0) continue;
              const double t = (q.plane - o[q.axis]) / da;
              if (t <= 0 || t >= best) continue;
              const double pu = o[q.uAxis] + t * d[q.uAxis];
              if (pu < q.uMin || pu > q.uMax) continue;
              const double pv = o[q.vAxis] + t * d[q.vAxis];
              if (pv < q.vMin || pv > q.vMax) continue;
              best = t;
              bestQ = qi;
            }
            if (bestQ < 0) {
              if (drow) drow[x] = 0.0f;
              if (crow) crow[x] = scene.sky.colour(d);
              continue;
            }
            if (drow) drow[x] = static_cast<float>(best);
            if (!crow) continue;
            const Quad& q = scene.quads[bestQ];
            const Material& m = q.material;
            const double pu = (m.flipU ? -1 : 1) * (o[q.uAxis] + best * d[q.uAxis]);
            const double pv = (m.flipV ? -1 : 1) * (o[q.vAxis] + best * d[q.vAxis]);
            double tu = pu * m.texelsPerMetre + m.offsetU, tv = pv * m.texelsPerMetre + m.offsetV;
            if (m.swapUV) std::swap(tu, tv);
            const double cosInc = std::max(std::abs(d[q.axis]) / d.norm(), 0.2);
            const double footprint = best * m.texelsPerMetre / (f * cosInc);
            const float lod = footprint > 1.0 ? static_cast<float>(std::log2(footprint)) : 0.0f;
            const Texture& tex = scene.textures[m.texture];
            cv::Vec3f c = tex.sample(static_cast<float>(std::fmod(tu, 65536.0)), static_cast<float>(std::fmod(tv, 65536.0)), lod);
            float bright = 1.0f;
            if (m.macroStrength > 0 && scene.macro.levels() > 0) {
              float mu = static_cast<float>(pu * m.macroTexelsPerMetre + m.macroOffsetU);
              float mv = static_cast<float>(pv * m.macroTexelsPerMetre + m.macroOffsetV);
              const double mfoot = best * m.macroTexelsPerMetre / (f * cosInc);
              const float mlod = mfoot > 1.0 ? static_cast<float>(std::log2(mfoot)) : 0.0f;
              bright = 1.0f + m.macroStrength * (scene.macro.sample(mu, mv, mlod)[0] / 127.5f - 1.0f);
            }
            crow[x] = cv::Vec3f(c[0] * m.tint[0] * bright, c[1] * m.tint[1] * bright, c[2] * m.tint[2] * bright);
          }
        }
      }
    }
  });
}

RenderedImage toRenderedImage(const cv::Mat& colourF, const cv::Mat& depth) {
  RenderedImage out;
  colourF.convertTo(out.colour, CV_8UC3);
  cv::cvtColor(out.colour, out.grey, cv::COLOR_BGR2GRAY);
  out.depth = depth;
  return out;
}

RenderedImage Renderer::renderImage(const SE3& T_wc, const PinholeCamera& camera) const {
  cv::Mat colourF, depth;
  render(T_wc, camera, &colourF, &depth);
  return toRenderedImage(colourF, depth);
}

}  // namespace interpslam
