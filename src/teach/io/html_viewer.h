// The HTML viewer of a motion: ONE self-contained file that works offline from file://.
//
// three.js (npm `three`, pinned in third_party/npm and installed by scripts/setup_npm.sh) is
// read from the npm cache when the viewer is written and inlined into the page, because a
// file:// page cannot load scripts by URL. The page shows a stick figure (bones as cylinders,
// joints as spheres) on a ground grid, Y up (teach's Z-up joints are converted with
// body::kZupToYup), an orbit camera (drag to rotate, wheel to zoom), play/pause, a scrub slider
// and the prompts on a timeline with the current one highlighted. The motion is embedded as
// JSON in <script type="application/json" id="teach-motion">:
//   {"format":"teach-motion","version":1,"fps","frames","up":"y","units":"m","joint_names",
//    "parents","texts","lengths","joints":[[66 numbers: x,y,z per joint] per frame]}
// `viewer.html#frame=N` (or `#t=SECONDS`) opens at that frame, `&paused` without playing.
// After its first successful render the page logs `teach-viewer: ready <frames> frames`; any
// failure is logged as `teach-viewer: error <message>` and shown on the page.
#pragma once

#include <filesystem>
#include <string>

#include "teach/body/motion_result.h"

namespace teach::io {

// The folder of the three.js build that viewers inline: teach::data_dir() / "three/build" (the
// npm package three: its build/ folder, package.json and LICENSE).
std::filesystem::path default_three_dir();

// The three.js ES module build inlined into viewers (three.module.min.js, else three.module.js,
// in `dir`); throws teach::Error naming the setup command when it is missing.
std::filesystem::path three_module_path(const std::filesystem::path& dir = default_three_dir());

// The whole page as a string (what write_html_viewer writes). Validates `m` first.
std::string html_viewer(const body::MotionResult& m, const std::filesystem::path& three_dir = default_three_dir());

// Writes html_viewer(m) to `path` atomically (temp file + rename).
void write_html_viewer(const std::filesystem::path& path, const body::MotionResult& m);

}  // namespace teach::io
