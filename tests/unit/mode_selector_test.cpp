// The PD hierarchy's choice per frame: up one mode only after it held for a run of frames,
// down at once, a coverage band between rising and staying, forcing a mode.
#include <gtest/gtest.h>

#include "core/predict/mode_selector.h"

namespace pd::predict {
namespace {

ModeOffer rich() { return {true, 5000, 0.97, 6, 0.98}; }

TEST(ModeSelector, StartsOnThePlaneAndRisesToTheModelOnlyAfterItHeld) {
  ModeSelectorConfig c;
  c.frames_to_rise = 3;
  ModeSelector s(c);
  ModeOffer o{true, 0, -1, 0, -1};
  EXPECT_EQ(s.choose(o), Mode::Plane);   // the plane needs nothing but the frame
  EXPECT_NE(s.reason().find("model: mesh has 0 facets"), std::string::npos) << s.reason();
  o = rich();
  EXPECT_EQ(s.choose(o), Mode::Plane);
  EXPECT_EQ(s.choose(o), Mode::Plane);
  EXPECT_EQ(s.choose(o), Mode::Model);   // third frame in a row
  EXPECT_EQ(s.reason(), "model: rose from plane");
}

TEST(ModeSelector, AFlickeringModelDoesNotFlickerTheDisplay) {
  ModeSelectorConfig c;
  c.frames_to_rise = 3;
  ModeSelector s(c);
  ModeOffer good = rich(), poor = rich();
  poor.model_coverage = 0.5;
  for (int i = 0; i < 10; ++i) {
    EXPECT_NE(s.choose(i % 2 ? good : poor), Mode::Model) << i;
  }
  // Structure was good throughout, so it was reached; the model never held three frames.
  EXPECT_EQ(s.mode(), Mode::Structure);
}

TEST(ModeSelector, FallsAtOnceAndKeepsAModeInsideTheCoverageBand) {
  ModeSelectorConfig c;
  c.frames_to_rise = 1;
  ModeSelector s(c);
  ModeOffer o = rich();
  ASSERT_EQ(s.choose(o), Mode::Model);   // good from the first frame, and one frame is the run
  o.model_coverage = 0.55;   // below rising (0.60), above staying (0.50): stays
  EXPECT_EQ(s.choose(o), Mode::Model);
  o.keyframes_near = 1;      // out of the keyframes' reach: falls to structure, now
  EXPECT_EQ(s.choose(o), Mode::Structure);
  EXPECT_NE(s.reason().find("fell from model"), std::string::npos) << s.reason();
  o = {false, 0, -1, 0, -1};
  EXPECT_EQ(s.choose(o), Mode::Delayed);
}

TEST(ModeSelector, AForcedModeIsUsedWhenItCanRenderAndSaysWhyNotOtherwise) {
  ModeSelectorConfig c;
  c.forced = Mode::Model;
  ModeSelector s(c);
  EXPECT_EQ(s.choose(rich()), Mode::Model);
  ModeOffer o = rich();
  o.mesh_facets = 10;
  EXPECT_EQ(s.choose(o), Mode::Plane);
  EXPECT_NE(s.reason().find("forced, but mesh has 10 facets"), std::string::npos) << s.reason();
}

}  // namespace
}  // namespace pd::predict
