#include "mocks/scene/synthetic_scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <opencv2/imgproc.hpp>

namespace pd::mocks {
namespace {

using Rng = std::mt19937_64;

int uniform_int(Rng& r, int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(r); }
double uniform(Rng& r, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(r); }

cv::Scalar rgb(int r, int g, int b) { return cv::Scalar(r, g, b); }

// Adds fine grain so no surface is flat colour (real surfaces never are; trackers and
// image metrics both depend on it).
void grain(cv::Mat& img, Rng& r, double sigma) {
  cv::Mat noise(img.size(), CV_16SC3);
  cv::RNG cv_rng(r());
  cv_rng.fill(noise, cv::RNG::NORMAL, 0, sigma);
  cv::Mat tmp;
  img.convertTo(tmp, CV_16SC3);
  tmp += noise;
  tmp.convertTo(img, CV_8UC3);
}

cv::Mat mat_texture(Rng& r) {
  // Anti-static bench mat: blue-grey with a printed 25 mm grid and scuffs.
  cv::Mat m(1024, 1024, CV_8UC3, rgb(70, 90, 110));
  // Large stains and wear: the low spatial frequencies real surfaces have.
  for (int k = 0; k < 60; ++k) {
    const cv::Point c(uniform_int(r, 0, 1023), uniform_int(r, 0, 1023));
    cv::ellipse(m, c, {uniform_int(r, 30, 140), uniform_int(r, 20, 90)}, uniform(r, 0, 180), 0, 360,
                rgb(uniform_int(r, 50, 100), uniform_int(r, 70, 115), uniform_int(r, 90, 135)), -1);
  }
  cv::GaussianBlur(m, m, {0, 0}, 12.0);
  for (int i = 0; i < 1024; i += 85) {
    cv::line(m, {i, 0}, {i, 1023}, rgb(100, 120, 140), 3);
    cv::line(m, {0, i}, {1023, i}, rgb(100, 120, 140), 3);
  }
  for (int k = 0; k < 120; ++k) {
    const cv::Point c(uniform_int(r, 0, 1023), uniform_int(r, 0, 1023));
    cv::ellipse(m, c, {uniform_int(r, 6, 30), uniform_int(r, 2, 6)}, uniform(r, 0, 180), 0, 360,
                rgb(uniform_int(r, 55, 110), uniform_int(r, 75, 125), uniform_int(r, 95, 140)), -1);
  }
  for (int k = 0; k < 40; ++k)
    cv::putText(m, std::to_string(k * 25), {uniform_int(r, 0, 980), uniform_int(r, 20, 1020)},
                cv::FONT_HERSHEY_SIMPLEX, 0.7, rgb(140, 160, 175), 2);
  grain(m, r, 3);
  return m;
}

cv::Mat pcb_texture(Rng& r, cv::Scalar base) {
  const int n = 1024;
  cv::Mat m(n, n, CV_8UC3, base);
  const cv::Scalar copper = rgb(190, 150, 60), pad = rgb(215, 205, 180), silk = rgb(235, 235, 225);
  // Copper pours and shaded zones: large shapes, as on real boards.
  for (int k = 0; k < 14; ++k) {
    const cv::Point o(uniform_int(r, 0, n - 200), uniform_int(r, 0, n - 200));
    const cv::Point e(o.x + uniform_int(r, 80, 380), o.y + uniform_int(r, 80, 380));
    const double mix = uniform(r, 0.25, 0.6);
    cv::rectangle(m, o, e, copper * mix + base * (1.0 - mix), -1);
  }
  for (int k = 0; k < 6; ++k)
    cv::circle(m, {uniform_int(r, 0, n - 1), uniform_int(r, 0, n - 1)}, uniform_int(r, 40, 120),
               base * uniform(r, 0.55, 0.8), -1);
  // Manhattan traces.
  for (int k = 0; k < 70; ++k) {
    cv::Point p(uniform_int(r, 0, n - 1), uniform_int(r, 0, n - 1));
    const int w = uniform_int(r, 3, 9);
    for (int s = 0; s < 4; ++s) {
      cv::Point q = p;
      if (uniform_int(r, 0, 1)) q.x = std::clamp(p.x + uniform_int(r, -300, 300), 0, n - 1);
      else q.y = std::clamp(p.y + uniform_int(r, -300, 300), 0, n - 1);
      cv::line(m, p, q, copper * 0.6 + base * 0.4, w);
      p = q;
    }
    cv::circle(m, p, w + 4, pad, -1);
    cv::circle(m, p, w / 2 + 1, rgb(30, 30, 30), -1);
  }
  // Pad rows of footprints and silkscreen outlines with reference designators.
  for (int k = 0; k < 25; ++k) {
    const cv::Point o(uniform_int(r, 20, n - 160), uniform_int(r, 20, n - 120));
    const int pads = uniform_int(r, 2, 12), pitch = uniform_int(r, 10, 18);
    for (int i = 0; i < pads; ++i) {
      cv::rectangle(m, {o.x + i * pitch, o.y}, {o.x + i * pitch + pitch / 2, o.y + 14}, pad, -1);
      cv::rectangle(m, {o.x + i * pitch, o.y + 60}, {o.x + i * pitch + pitch / 2, o.y + 74}, pad, -1);
    }
    cv::rectangle(m, {o.x - 6, o.y - 6}, {o.x + pads * pitch + 4, o.y + 80}, silk, 2);
    static const char* kPrefix[] = {"U", "R", "C", "J", "Q", "D", "L"};
    cv::putText(m, std::string(kPrefix[uniform_int(r, 0, 6)]) + std::to_string(uniform_int(r, 1, 99)),
                {o.x, o.y + 108}, cv::FONT_HERSHEY_SIMPLEX, 0.9, silk, 2);
  }
  for (int k = 0; k < 4; ++k) cv::circle(m, {k % 2 ? 40 : n - 40, k / 2 ? 40 : n - 40}, 22, pad, -1);
  grain(m, r, 3);
  return m;
}

cv::Mat chip_texture(Rng& r) {
  cv::Mat m(128, 256, CV_8UC3, rgb(28, 28, 32));
  static const char* kNames[] = {"ATMEGA", "STM32", "LM358", "NE555", "FT232", "MAX232", "TPS54", "ESP32"};
  cv::putText(m, kNames[uniform_int(r, 0, 7)], {12, 58}, cv::FONT_HERSHEY_SIMPLEX, 1.2, rgb(200, 200, 200), 2);
  cv::putText(m, std::to_string(uniform_int(r, 1000, 9999)) + "-" + std::to_string(uniform_int(r, 10, 99)),
              {12, 104}, cv::FONT_HERSHEY_SIMPLEX, 0.9, rgb(170, 170, 170), 2);
  cv::circle(m, {236, 20}, 8, rgb(60, 60, 64), -1);
  grain(m, r, 4);
  return m;
}

cv::Mat solid_texture(Rng& r, cv::Scalar c, int size = 64) {
  cv::Mat m(size, size, CV_8UC3, c);
  for (int y = 0; y < size; y += 8) cv::line(m, {0, y}, {size - 1, y}, c * 0.85, 1);
  grain(m, r, 7);
  return m;
}

cv::Mat heatsink_texture(Rng& r) {
  cv::Mat m(256, 256, CV_8UC3, rgb(150, 155, 160));
  for (int x = 0; x < 256; x += 16) cv::rectangle(m, {x, 0}, {x + 5, 255}, rgb(90, 95, 100), -1);
  grain(m, r, 5);
  return m;
}

cv::Mat letter_texture(char letter) {
  cv::Mat m(256, 256, CV_8UC3, rgb(245, 245, 240));
  cv::rectangle(m, {4, 4}, {251, 251}, rgb(20, 20, 20), 6);
  const std::string s(1, letter);
  int base = 0;
  const cv::Size ts = cv::getTextSize(s, cv::FONT_HERSHEY_DUPLEX, 7.0, 16, &base);
  cv::putText(m, s, {(256 - ts.width) / 2, (256 + ts.height) / 2}, cv::FONT_HERSHEY_DUPLEX, 7.0, rgb(15, 15, 15), 16,
              cv::LINE_AA);
  return m;
}

bool overlaps(const std::vector<cv::Rect2d>& used, const cv::Rect2d& r) {
  for (const auto& u : used)
    if ((u & r).area() > 0) return true;
  return false;
}

}  // namespace

SyntheticScene SyntheticScene::workbench() {
  SyntheticScene s;
  Rng r(20101201);
  auto add_texture = [&](cv::Mat m) {
    s.textures.push_back(std::move(m));
    return static_cast<int>(s.textures.size() - 1);
  };
  const int mat = add_texture(mat_texture(r));
  const int bench_side = add_texture(solid_texture(r, rgb(120, 100, 80)));
  const int enclosure = add_texture(solid_texture(r, rgb(60, 60, 66)));
  s.boxes.push_back({{-0.6, -0.45, -0.03}, {0.6, 0.45, 0.0}, mat, bench_side, 500.0, "bench"});

  struct Panel {
    double x0, y0, x1, y1, h;
    cv::Scalar colour;
    char letter;
  };
  const Panel panels[] = {
      {-0.42, -0.30, -0.12, -0.05, 0.035, rgb(30, 110, 50), 'A'},
      {-0.05, -0.33, 0.28, -0.03, 0.080, rgb(25, 90, 45), 'B'},
      {-0.40, 0.04, -0.10, 0.32, 0.120, rgb(35, 60, 120), 'C'},
      {0.02, 0.05, 0.36, 0.31, 0.050, rgb(120, 40, 40), 'D'},
      {0.40, -0.36, 0.54, 0.36, 0.020, rgb(30, 100, 60), 0},
  };
  const int heatsink = add_texture(heatsink_texture(r));
  std::vector<int> chip_textures;
  for (int i = 0; i < 10; ++i) chip_textures.push_back(add_texture(chip_texture(r)));
  const int cap_top = add_texture(solid_texture(r, rgb(200, 190, 170)));
  const int cap_side = add_texture(solid_texture(r, rgb(30, 60, 150)));
  const int connector = add_texture(solid_texture(r, rgb(230, 230, 220)));
  const int chip_side = add_texture(solid_texture(r, rgb(40, 40, 44)));

  for (const auto& p : panels) {
    const int tex = add_texture(pcb_texture(r, p.colour));
    s.boxes.push_back({{p.x0, p.y0, 0.0}, {p.x1, p.y1, p.h}, tex, enclosure, 2000.0, "panel"});
    std::vector<cv::Rect2d> used;
    if (p.letter) {
      const double size = 0.05;
      const double cx = uniform(r, p.x0 + 0.04, p.x1 - 0.04), cy = uniform(r, p.y0 + 0.04, p.y1 - 0.04);
      const int lt = add_texture(letter_texture(p.letter));
      s.boxes.push_back({{cx - size / 2, cy - size / 2, p.h}, {cx + size / 2, cy + size / 2, p.h + 0.003}, lt,
                         connector, 2000.0, std::string("letter ") + p.letter});
      s.targets.push_back({p.letter, {cx, cy, p.h + 0.003}, size});
      used.push_back({cx - size / 2 - 0.005, cy - size / 2 - 0.005, size + 0.01, size + 0.01});
    }
    const int count = static_cast<int>((p.x1 - p.x0) * (p.y1 - p.y0) * 180.0) + 4;
    for (int k = 0, tries = 0; k < count && tries < 400; ++tries) {
      const int kind = uniform_int(r, 0, 9);
      double w, d, h;
      int top, side;
      std::string what;
      if (kind < 5) {
        w = uniform(r, 0.012, 0.035), d = w * uniform(r, 0.4, 1.0), h = uniform(r, 0.002, 0.006);
        top = chip_textures[uniform_int(r, 0, 9)], side = chip_side, what = "chip";
      } else if (kind < 8) {
        w = d = uniform(r, 0.006, 0.014), h = uniform(r, 0.010, 0.028);
        top = cap_top, side = cap_side, what = "capacitor";
      } else if (kind < 9) {
        w = uniform(r, 0.02, 0.05), d = uniform(r, 0.008, 0.014), h = uniform(r, 0.008, 0.014);
        top = connector, side = connector, what = "connector";
      } else {
        w = d = uniform(r, 0.03, 0.05), h = uniform(r, 0.025, 0.04);
        top = heatsink, side = heatsink, what = "heatsink";
      }
      const double x = uniform(r, p.x0 + 0.005, p.x1 - 0.005 - w), y = uniform(r, p.y0 + 0.005, p.y1 - 0.005 - d);
      const cv::Rect2d rect(x, y, w, d);
      if (x < p.x0 || y < p.y0 || overlaps(used, rect)) continue;
      used.push_back(rect);
      s.boxes.push_back({{x, y, p.h}, {x + w, y + d, p.h + h}, top, side, 3000.0, what});
      ++k;
    }
  }
  return s;
}

std::vector<geo::Vec3> SyntheticScene::sample_surface_points(int count, uint64_t seed) const {
  Rng r(seed);
  std::vector<geo::Vec3> out;
  while (static_cast<int>(out.size()) < count) {
    const double x = uniform(r, -0.55, 0.55), y = uniform(r, -0.42, 0.42);
    double top = -1e9;
    for (const auto& b : boxes)
      if (x >= b.min.x() && x <= b.max.x() && y >= b.min.y() && y <= b.max.y()) top = std::max(top, b.max.z());
    if (top > -1e8) out.emplace_back(x, y, top);
  }
  return out;
}

double SyntheticScene::distance_to_surface(const geo::Vec3& p) const {
  double outside = std::numeric_limits<double>::infinity();
  double inside = 0;   // the deepest any box holds p: the union's boundary is at least this far
  for (const auto& b : boxes) {
    const geo::Vec3 below = b.min - p, above = p - b.max;
    const geo::Vec3 out = below.cwiseMax(above).cwiseMax(0.0);
    if (out.squaredNorm() > 0) {
      outside = std::min(outside, out.norm());
    } else {
      inside = std::max(inside, (-below).cwiseMin(-above).minCoeff());
    }
  }
  return inside > 0 ? inside : (std::isfinite(outside) ? outside : 0.0);
}


SyntheticScene::TriangleMesh SyntheticScene::surface_mesh(double max_edge) const {
  TriangleMesh m;
  // A face from corner o along edges u and v (u x v points out), cut into a grid.
  auto face = [&](const geo::Vec3& o, const geo::Vec3& u, const geo::Vec3& v) {
    const int nu = std::max(1, static_cast<int>(std::ceil(u.norm() / max_edge)));
    const int nv = std::max(1, static_cast<int>(std::ceil(v.norm() / max_edge)));
    const auto first = static_cast<uint32_t>(m.vertices.size());
    for (int j = 0; j <= nv; ++j)
      for (int i = 0; i <= nu; ++i) m.vertices.push_back((o + u * (double(i) / nu) + v * (double(j) / nv)).cast<float>());
    auto at = [&](int i, int j) { return first + static_cast<uint32_t>(j * (nu + 1) + i); };
    for (int j = 0; j < nv; ++j)
      for (int i = 0; i < nu; ++i) {
        m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
        m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
      }
  };
  for (const auto& b : boxes) {
    const geo::Vec3 lo = b.min, hi = b.max, d = hi - lo;
    const geo::Vec3 x(d.x(), 0, 0), y(0, d.y(), 0), z(0, 0, d.z());
    face({lo.x(), lo.y(), hi.z()}, x, y);    // top, +z
    face(lo, x, z);                          // -y side
    face({hi.x(), lo.y(), lo.z()}, y, z);    // +x
    face({hi.x(), hi.y(), lo.z()}, -x, z);   // +y
    face({lo.x(), hi.y(), lo.z()}, -y, z);   // -x
  }
  return m;
}

}  // namespace pd::mocks
