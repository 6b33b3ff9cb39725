#include "console/sim/rig_config.h"

#include <cmath>
#include <numbers>
#include <set>

#include <fmt/format.h>

#include "core/io/bounded_file.h"

namespace pd::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

nlohmann::json vec(const geo::Vec3& v) { return {v.x(), v.y(), v.z()}; }

// Reads one JSON object strictly: every key must be known, every value of the right type
// and range. The first problem ends the read with a message naming the key's path.
class Reader {
 public:
  Reader(const nlohmann::json& j, std::string path) : j_(j), path_(std::move(path)) {}

  std::expected<void, std::string> number(const char* key, double& out, double lo, double hi) {
    seen_.insert(key);
    if (!j_.contains(key)) return {};
    const auto& v = j_[key];
    if (!v.is_number()) return std::unexpected(fmt::format("{}{}: expected a number", path_, key));
    const double d = v.get<double>();
    if (!(d >= lo && d <= hi)) return std::unexpected(fmt::format("{}{}: {} is outside [{}, {}]", path_, key, d, lo, hi));
    out = d;
    return {};
  }
  std::expected<void, std::string> vec3(const char* key, geo::Vec3& out, double limit) {
    seen_.insert(key);
    if (!j_.contains(key)) return {};
    const auto& v = j_[key];
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number())
      return std::unexpected(fmt::format("{}{}: expected [x, y, z]", path_, key));
    for (int i = 0; i < 3; ++i) {
      const double d = v[i].get<double>();
      if (!(std::abs(d) <= limit))
        return std::unexpected(fmt::format("{}{}[{}]: {} is beyond +-{}", path_, key, i, d, limit));
      out[i] = d;
    }
    return {};
  }
  std::expected<void, std::string> boolean(const char* key, bool& out) {
    seen_.insert(key);
    if (!j_.contains(key)) return {};
    if (!j_[key].is_boolean()) return std::unexpected(fmt::format("{}{}: expected true or false", path_, key));
    out = j_[key].get<bool>();
    return {};
  }
  std::expected<void, std::string> text(const char* key, std::string& out, std::initializer_list<const char*> allowed) {
    seen_.insert(key);
    if (!j_.contains(key)) return {};
    if (!j_[key].is_string()) return std::unexpected(fmt::format("{}{}: expected a string", path_, key));
    const auto s = j_[key].get<std::string>();
    for (const char* a : allowed)
      if (s == a) {
        out = s;
        return {};
      }
    std::string list;
    for (const char* a : allowed) list += fmt::format("{}'{}'", list.empty() ? "" : ", ", a);
    return std::unexpected(fmt::format("{}{}: '{}' is not one of {}", path_, key, s, list));
  }
  // The sub-object at `key` (an empty one when absent).
  std::expected<Reader, std::string> object(const char* key) {
    seen_.insert(key);
    static const nlohmann::json kEmpty = nlohmann::json::object();
    if (!j_.contains(key)) return Reader(kEmpty, path_ + key + ".");
    if (!j_[key].is_object()) return std::unexpected(fmt::format("{}{}: expected an object", path_, key));
    return Reader(j_[key], path_ + key + ".");
  }
  std::expected<void, std::string> no_unknown_keys() const {
    for (const auto& [k, v] : j_.items())
      if (!seen_.contains(k)) return std::unexpected(fmt::format("{}{}: unknown key", path_, k));
    return {};
  }

 private:
  const nlohmann::json& j_;
  std::string path_;
  std::set<std::string> seen_;
};

#define PD_TRY(expr)                                   \
  if (auto pd_try_ = (expr); !pd_try_) return std::unexpected(pd_try_.error())

}  // namespace

geo::Pose RigConfig::hand_eye() const {
  const geo::Vec3 r = hand_eye_rotation_deg * kDeg;
  return geo::make_pose(geo::rot_z(r.z()) * geo::rot_y(r.y()) * geo::rot_x(r.x()), hand_eye_translation_m);
}

geo::Pose RigConfig::home() const { return geo::look_at(home_eye_m, home_target_m, {0.0, -1.0, 0.0}); }

nlohmann::json to_json(const RigConfig& c) {
  return {{"arm",
           {{"model", c.arm},
            {"reach_m", c.reach_m},
            {"hand_eye", {{"translation_m", vec(c.hand_eye_translation_m)}, {"rotation_deg", vec(c.hand_eye_rotation_deg)}}},
            {"home", {{"eye_m", vec(c.home_eye_m)}, {"target_m", vec(c.home_target_m)}}}}},
          {"camera", {{"fps", c.camera_fps}, {"noise_sigma", c.camera_noise_sigma}, {"blur_sigma_px", c.camera_blur_sigma_px}}},
          {"teleop", {{"translation_scale", c.teleop_translation_scale}, {"rotation_scale", c.teleop_rotation_scale}}},
          {"link", {{"up_share", c.link_up_share}, {"jpeg_quality", c.link_jpeg_quality}}},
          {"predict", {{"plane_depth_fraction_of_reach", c.plane_depth_fraction_of_reach}}},
          {"recon",
           {{"enabled", c.recon_enabled},
            {"kinematic_noise",
             {{"sigma_m", c.kinematic_noise.sigma_m},
              {"sigma_deg", c.kinematic_noise.sigma_deg},
              {"hand_eye_error_m", c.kinematic_noise.hand_eye_error_m},
              {"hand_eye_error_deg", c.kinematic_noise.hand_eye_error_deg}}}}}};
}

namespace {

std::expected<RigConfig, std::string> read(const nlohmann::json& j) {
  if (!j.is_object()) return std::unexpected(std::string("expected a JSON object"));
  RigConfig c;
  Reader root(j, "");
  {
    auto arm = root.object("arm");
    PD_TRY(arm);
    PD_TRY(arm->text("model", c.arm, {"carrier6"}));
    PD_TRY(arm->number("reach_m", c.reach_m, 0.2, 3.0));
    auto he = arm->object("hand_eye");
    PD_TRY(he);
    PD_TRY(he->vec3("translation_m", c.hand_eye_translation_m, 0.5));
    PD_TRY(he->vec3("rotation_deg", c.hand_eye_rotation_deg, 180.0));
    PD_TRY(he->no_unknown_keys());
    auto home = arm->object("home");
    PD_TRY(home);
    PD_TRY(home->vec3("eye_m", c.home_eye_m, 3.0));
    PD_TRY(home->vec3("target_m", c.home_target_m, 3.0));
    PD_TRY(home->no_unknown_keys());
    PD_TRY(arm->no_unknown_keys());
  }
  {
    auto cam = root.object("camera");
    PD_TRY(cam);
    PD_TRY(cam->number("fps", c.camera_fps, 1.0, 240.0));
    PD_TRY(cam->number("noise_sigma", c.camera_noise_sigma, 0.0, 50.0));
    PD_TRY(cam->number("blur_sigma_px", c.camera_blur_sigma_px, 0.0, 10.0));
    PD_TRY(cam->no_unknown_keys());
  }
  {
    auto t = root.object("teleop");
    PD_TRY(t);
    PD_TRY(t->number("translation_scale", c.teleop_translation_scale, 0.05, 50.0));
    PD_TRY(t->number("rotation_scale", c.teleop_rotation_scale, 0.05, 10.0));
    PD_TRY(t->no_unknown_keys());
  }
  {
    auto l = root.object("link");
    PD_TRY(l);
    PD_TRY(l->number("up_share", c.link_up_share, 0.0, 1.0));
    double q = c.link_jpeg_quality;
    PD_TRY(l->number("jpeg_quality", q, 0.0, 100.0));
    if (q != std::floor(q)) return std::unexpected(fmt::format("link.jpeg_quality: {} is not a whole number", q));
    c.link_jpeg_quality = static_cast<int>(q);
    PD_TRY(l->no_unknown_keys());
  }
  {
    auto p = root.object("predict");
    PD_TRY(p);
    PD_TRY(p->number("plane_depth_fraction_of_reach", c.plane_depth_fraction_of_reach, 0.05, 2.0));
    PD_TRY(p->no_unknown_keys());
  }
  {
    auto r = root.object("recon");
    PD_TRY(r);
    PD_TRY(r->boolean("enabled", c.recon_enabled));
    auto n = r->object("kinematic_noise");
    PD_TRY(n);
    PD_TRY(n->number("sigma_m", c.kinematic_noise.sigma_m, 0.0, 0.1));
    PD_TRY(n->number("sigma_deg", c.kinematic_noise.sigma_deg, 0.0, 10.0));
    PD_TRY(n->number("hand_eye_error_m", c.kinematic_noise.hand_eye_error_m, 0.0, 0.1));
    PD_TRY(n->number("hand_eye_error_deg", c.kinematic_noise.hand_eye_error_deg, 0.0, 10.0));
    PD_TRY(n->no_unknown_keys());
    PD_TRY(r->no_unknown_keys());
  }
  PD_TRY(root.no_unknown_keys());
  if ((c.home_eye_m - c.home_target_m).norm() < 1e-3)
    return std::unexpected(std::string("arm.home: eye_m and target_m coincide"));
  return c;
}

}  // namespace

std::expected<RigConfig, std::string> rig_config_from_json(const nlohmann::json& j, const std::string& where) {
  auto c = read(j);
  if (!c) return std::unexpected(fmt::format("{}: {}", where, c.error()));
  return c;
}

std::expected<RigConfig, std::string> load_rig_config(const std::string& path) {
  // The defaults print as under 1 KiB: a megabyte is no rig configuration.
  auto text = io::read_bounded_file(path, size_t{1} << 20, "a rig configuration (JSON, as --print-config writes it)");
  if (!text) return std::unexpected(text.error());
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(*text);
  } catch (const nlohmann::json::parse_error& e) {
    return std::unexpected(fmt::format("{}: not valid JSON (byte {}): {}", path, e.byte, e.what()));
  } catch (const nlohmann::json::exception& e) {   // a number beyond a double's range (1e400)
    return std::unexpected(fmt::format("{}: not valid JSON: {}", path, e.what()));
  }
  return rig_config_from_json(j, path);
}

cli::Flag rig_config_flag(std::string help, RigConfig& target) {
  return {"config", true, std::move(help), [&target](const std::string& v) -> std::expected<void, std::string> {
            auto c = load_rig_config(v);
            if (!c) return std::unexpected(c.error());
            target = *c;
            return {};
          }};
}

cli::Flag mode_flag(std::optional<predict::Mode>& target) {
  return {"mode", true, "auto (the hierarchy chooses), plane, structure or model: the mode shown when it can render",
          [&target](const std::string& v) -> std::expected<void, std::string> {
            if (v == "auto") target.reset();
            else if (v == "plane") target = predict::Mode::Plane;
            else if (v == "structure") target = predict::Mode::Structure;
            else if (v == "model") target = predict::Mode::Model;
            else return std::unexpected(fmt::format("'{}' is not auto, plane, structure or model", v));
            return {};
          }};
}

}  // namespace pd::sim
