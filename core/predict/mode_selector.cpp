#include "core/predict/mode_selector.h"

#include <fmt/format.h>

namespace pd::predict {

bool ModeSelector::good(Mode m, const ModeOffer& o, bool staying, std::string& why) const {
  const double need = staying ? config_.keep_coverage : config_.min_coverage;
  switch (m) {
    case Mode::Delayed:
      return true;
    case Mode::Plane:
      if (!o.plane) why = "the plane warp failed";
      return o.plane;
    case Mode::Structure:
      if (o.mesh_facets < config_.min_facets) {
        why = fmt::format("mesh has {} facets (needs {})", o.mesh_facets, config_.min_facets);
        return false;
      }
      if (o.structure_coverage < need) {
        why = fmt::format("newest frame textures {:.0f}% of the view through the mesh (needs {:.0f}%)",
                          100 * std::max(o.structure_coverage, 0.0), 100 * need);
        return false;
      }
      return true;
    case Mode::Model:
      if (o.mesh_facets < config_.min_facets) {
        why = fmt::format("mesh has {} facets (needs {})", o.mesh_facets, config_.min_facets);
        return false;
      }
      if (o.keyframes_near < config_.min_keyframes) {
        why = fmt::format("{} keyframes near the view (needs {})", o.keyframes_near, config_.min_keyframes);
        return false;
      }
      if (o.model_coverage < need) {
        why = fmt::format("keyframes texture {:.0f}% of the view (needs {:.0f}%)", 100 * std::max(o.model_coverage, 0.0),
                          100 * need);
        return false;
      }
      return true;
  }
  return false;
}

Mode ModeSelector::choose(const ModeOffer& o) {
  std::string why;
  if (config_.forced) {
    const Mode f = *config_.forced;
    if (good(f, o, true, why)) {
      mode_ = f;
      reason_ = fmt::format("{} forced", mode_name(f));
    } else {
      mode_ = o.plane ? Mode::Plane : Mode::Delayed;
      reason_ = fmt::format("{} forced, but {}", mode_name(f), why);
    }
    return mode_;
  }
  const auto rank = [](Mode m) { return static_cast<int>(m); };
  constexpr Mode kDown[] = {Mode::Model, Mode::Structure, Mode::Plane, Mode::Delayed};
  // How many frames in a row each mode has been good enough to rise to; why the best is not.
  std::string held;
  for (Mode m : kDown) {
    if (m == Mode::Delayed) break;
    std::string w;
    const bool ok = good(m, o, false, w);
    run_[rank(m)] = ok ? run_[rank(m)] + 1 : 0;
    if (!ok && held.empty() && rank(m) > rank(mode_)) held = fmt::format("{}: {}", mode_name(m), w);
  }
  // Fall at once from a mode no longer good enough to the best one below that is.
  if (!good(mode_, o, true, why)) {
    const Mode was = mode_;
    for (Mode m : kDown) {
      std::string w;
      if (rank(m) < rank(was) && good(m, o, true, w)) {
        mode_ = m;
        break;
      }
    }
    reason_ = fmt::format("{}: fell from {}: {}", mode_name(mode_), mode_name(was), why);
    return mode_;
  }
  // Rise to the best mode that has been good for a run of frames (the plane at once: it
  // needs nothing but the frame).
  const Mode was = mode_;
  for (Mode m : kDown) {
    if (rank(m) <= rank(mode_)) break;
    if (run_[rank(m)] >= (m == Mode::Plane ? 1 : config_.frames_to_rise)) {
      mode_ = m;
      break;
    }
  }
  reason_ = std::string(mode_name(mode_));
  if (mode_ != was) reason_ += fmt::format(": rose from {}", mode_name(was));
  if (!held.empty() && rank(mode_) < rank(Mode::Model)) reason_ += fmt::format(" ({})", held);
  return mode_;
}

}  // namespace pd::predict
