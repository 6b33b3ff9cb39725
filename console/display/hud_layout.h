#pragma once
// Where the console's window puts the view and the HUD's panels: a pure function of the
// window's size, the view's and the panels' content (no ImGui, no GL), so a test checks it.
//
// Beside: the window has room for the view at its native size (or a whole multiple of it) and
// a column of panels at its right: the panels go there, in the free space, never over the
// view. Below: the same with a row under the view (a tall window). Over: no room; the view
// fills the window and the panels lie over its edges, sized to their content, the status
// panels never over the view's centre (where the operator looks). In every case a panel
// stays inside the window and off the others, and one whose content is taller than the room
// it is given scrolls (nothing is cut off).
#include <functional>

namespace pd::display {

struct Rect {
  float x = 0, y = 0, w = 0, h = 0;
  bool empty() const { return w <= 0 || h <= 0; }
  bool intersects(const Rect& o) const { return x < o.x + o.w && o.x < x + w && y < o.y + o.h && o.y < y + h; }
  bool inside(const Rect& o) const { return x >= o.x && y >= o.y && x + w <= o.x + o.w && y + h <= o.y + o.h; }
};

// A panel's content, as the layout sizes it (the content alone: the layout adds the padding).
struct PanelContent {
  float width = 0;   // its widest line unwrapped (0: nothing to show)
  // Its height with its text wrapped to `w` (w < width: more rows than unwrapped).
  std::function<float(float w)> height_at;
  bool empty() const { return width <= 0; }
  float height(float w) const { return height_at ? height_at(w) : 0; }
};

// ImGui's measures, as the layout needs them (hud_style() reads the current ones).
struct HudStyle {
  float margin = 4;                // between panels, and from the window's edge
  float pad_x = 8, pad_y = 8;      // a panel's padding (ImGui's WindowPadding)
  float scrollbar = 14;            // the width a scrolling panel's bar takes
  float line = 13;                 // one line of text (the banner strip's height, less its padding)
  float min_column = 240;          // beside: the column the view must leave free, at least
  float min_row = 180;             // below: the same, under the view
};

struct HudContent {
  PanelContent banner;                      // the warnings, worst first (empty: none)
  PanelContent status, state;               // mode, delay, link, model | arm, master, display, trial
  PanelContent diag_console, diag_remote;   // the diagnostics (D): the console's counters, the remote's
};

enum class HudPlacement { Beside, Below, Over };
const char* placement_name(HudPlacement p);

struct PlacedPanel {
  Rect rect;              // empty: not shown (no content, or no room at all)
  bool scrolls = false;   // its content is taller than the rectangle: it scrolls
};

struct ConsoleLayout {
  HudPlacement placement = HudPlacement::Over;
  Rect window;
  Rect view;               // where the view is drawn, in the window's pixels
  float view_scale = 1;    // window pixels per view pixel
  Rect centre;             // the view's centre: no status panel over it
  PlacedPanel banner;
  PlacedPanel status, state;               // without `diagnostics` (placed even while H hides them)
  PlacedPanel diag_console, diag_remote;   // with `diagnostics`, in the status panels' place
};

// The window is window_w x window_h, the view view_w x view_h (its own pixels). With
// `diagnostics` the diagnostics panels take the status panels' place. The view's place
// depends on the sizes alone, never on the content: it does not move when the text changes.
ConsoleLayout console_layout(float window_w, float window_h, float view_w, float view_h, const HudContent& content,
                             bool diagnostics, const HudStyle& style = {});

// The panels over a view already placed at `view` (Over, as above): for a caller that placed
// the view itself (pd-sim's window).
ConsoleLayout console_layout_over(const Rect& window, const Rect& view, float view_scale, const HudContent& content,
                                  bool diagnostics, const HudStyle& style = {});

}  // namespace pd::display
