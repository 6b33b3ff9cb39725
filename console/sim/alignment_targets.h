#pragma once
// The alignment task's targets on the synthetic bench: each letter card, the pose from which
// the standard motion aligns with it, and the outline of its glyph on the card (found in the
// card's texture, placed where the renderer maps that texture).
#include <vector>

#include "console/display/alignment_task.h"
#include "mocks/scene/synthetic_scene.h"

namespace pd::sim {

std::vector<display::AlignmentTarget> alignment_targets(const mocks::SyntheticScene& scene);

}  // namespace pd::sim
