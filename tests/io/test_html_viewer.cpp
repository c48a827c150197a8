// The HTML viewer: one self-contained file (three.js inlined, no external URL, the motion as
// JSON in Y-up metres, the prompts), atomic writes and clear errors, and the real client:
// headless Chromium opens the file from file://, the page logs its ready line and nothing
// else, and the screenshot shows the figure (non-blank, both sides' colours).
#include <gtest/gtest.h>

#include <cstdlib>
#include <regex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "io/export_test_util.h"
#include "io/png_pixels.h"
#include "motion_fixture.h"
#include "teach/core/error.h"
#include "teach/io/html_viewer.h"
#include "test_util.h"

namespace teach::io {
namespace {

namespace fs = std::filesystem;
using teach::test::read_text;
using teach::test::TempDir;

const std::string kJsonOpen = "<script type=\"application/json\" id=\"teach-motion\">";

nlohmann::json embedded_motion(const std::string& html) {
  const size_t a = html.find(kJsonOpen);
  if (a == std::string::npos) throw std::runtime_error("no motion JSON element");
  const size_t b = html.find("</script>", a);
  return nlohmann::json::parse(html.substr(a + kJsonOpen.size(), b - a - kJsonOpen.size()));
}

// Sets an environment variable for the lifetime of the object.
struct EnvVar {
  std::string name;
  std::string old;
  bool had;
  EnvVar(std::string n, const std::string& value) : name(std::move(n)) {
    const char* o = std::getenv(name.c_str());
    had = o != nullptr;
    if (had) old = o;
    ::setenv(name.c_str(), value.c_str(), 1);
  }
  ~EnvVar() {
    if (had)
      ::setenv(name.c_str(), old.c_str(), 1);
    else
      ::unsetenv(name.c_str());
  }
};

TEST(HtmlViewer, SelfContainedWithMotionJsonAndPrompts) {
  const auto m = fixtures::fixture_motion(90, 30);
  TempDir dir;
  const auto path = dir / "viewer.html";
  write_html_viewer(path, m);
  const std::string html = read_text(path);

  // No resource is loaded from anywhere: no src/href attributes, no CSS url(), no imports; the
  // only absolute URL is the XHTML namespace name that three.js passes to createElementNS.
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);
  for (const std::regex& re : {std::regex("<script[^>]*\\ssrc\\s*="), std::regex("<link[\\s>]"),
                               std::regex("<(img|iframe|object|embed)[\\s>]"), std::regex("url\\("),
                               std::regex("@import"), std::regex("\\bimport\\s*\\(")})
    EXPECT_FALSE(std::regex_search(html, re));
  std::regex url("(https?:|wss?:|ftp:)//[^\"' )]*");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), url); it != std::sregex_iterator(); ++it)
    EXPECT_EQ(it->str(), "http://www.w3.org/1999/xhtml");
  EXPECT_EQ(html.find("export{"), std::string::npos);  // three is a classic script, not a module
  EXPECT_EQ(html.find("type=\"module\""), std::string::npos);

  // three.js is inlined (its REVISION constant and WebGLRenderer), once.
  EXPECT_NE(html.find("WebGLRenderer"), std::string::npos);
  EXPECT_NE(html.find("const THREE = (function ()"), std::string::npos);
  EXPECT_GT(html.size(), 300000u);
  EXPECT_NE(html.find("teach-viewer: ready"), std::string::npos);

  // The prompts appear in the title, and the motion JSON matches the motion (Y up, 0.1 mm).
  EXPECT_NE(html.find("<title>teach: walk forward, then turn and squat</title>"), std::string::npos);
  const auto j = embedded_motion(html);
  EXPECT_EQ(j["format"], "teach-motion");
  EXPECT_EQ(j["frames"], 90);
  EXPECT_DOUBLE_EQ(j["fps"].get<double>(), 30.0);
  EXPECT_EQ(j["up"], "y");
  EXPECT_EQ(j["texts"], (std::vector<std::string>{"walk forward", "turn and squat"}));
  EXPECT_EQ(j["lengths"], (std::vector<int64_t>{45, 45}));
  ASSERT_EQ(j["parents"].size(), 22u);
  EXPECT_EQ(j["parents"][18], 16);
  EXPECT_EQ(j["joint_names"][15], "head");
  ASSERT_EQ(j["joints"].size(), 90u);
  double worst = 0;
  for (int64_t t = 0; t < 90; ++t) {
    ASSERT_EQ(j["joints"][size_t(t)].size(), 66u);
    for (int k = 0; k < 22; ++k) {
      const auto y = test::yup_joint(m, t, k);
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(j["joints"][size_t(t)][size_t(3 * k + c)].get<double>() - y[size_t(c)]));
    }
  }
  EXPECT_LE(worst, 0.5e-4 + 1e-12);
  // The fixture stands up: the head is above the pelvis in the Y-up data.
  EXPECT_GT(j["joints"][0][3 * 15 + 1].get<double>(), j["joints"][0][1].get<double>() + 0.4);
}

TEST(HtmlViewer, PromptsThatLookLikeMarkupStayData) {
  auto m = fixtures::fixture_motion(40, 20);
  m.texts = {"</script><script>alert(1)</script> & <!-- \"jump\"", "wave <b>"};
  const std::string html = html_viewer(m);
  EXPECT_EQ(html.find("</script><script>alert(1)"), std::string::npos);
  EXPECT_EQ(html.find("<!-- \"jump"), std::string::npos);
  EXPECT_NE(html.find("<title>teach: &lt;/script&gt;&lt;script&gt;alert(1)&lt;/script&gt; &amp; &lt;!-- "
                      "&quot;jump&quot;, then wave &lt;b&gt;</title>"),
            std::string::npos);
  const auto j = embedded_motion(html);
  EXPECT_EQ(j["texts"][0], m.texts[0]);
  EXPECT_EQ(j["texts"][1], m.texts[1]);
  EXPECT_EQ(j["fps"], 20.0);
}

TEST(HtmlViewer, MissingThreeNamesTheSetupCommandAndWritesNothing) {
  TempDir dir;
  fs::create_directories(dir / "npm");
  EnvVar env("TEACH_DATA_DIR", (dir / "npm").string());
  EXPECT_EQ(default_three_dir(), dir / "npm" / "three" / "build");
  const auto out = dir / "v.html";
  try {
    write_html_viewer(out, fixtures::fixture_motion(30, 30));
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("three.js not found"), std::string::npos) << msg;
    EXPECT_NE(msg.find("scripts/setup.sh"), std::string::npos) << msg;
    EXPECT_NE(msg.find((dir / "npm").string()), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(out));
  EXPECT_TRUE(fs::is_empty(dir / "npm"));
}

TEST(HtmlViewer, RejectsABuildThatIsNotOneSelfContainedModule) {
  TempDir dir;
  const auto build = dir / "node_modules" / "three" / "build";
  fs::create_directories(build);
  // The split layout of three >= 0.171: three.module.js imports three.core.js.
  test::write_text(build / "three.module.js", "/* x */\nimport { A } from './three.core.js';\nexport { A };\n");
  try {
    (void)html_viewer(fixtures::fixture_motion(30, 30), build);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a self-contained three.js module build"), std::string::npos) << e.what();
  }
  test::write_text(build / "three.module.js", "const a = 1;\nexport { a as A };\nconsole.log(a);\n");
  EXPECT_THROW((void)html_viewer(fixtures::fixture_motion(30, 30), build), Error);
}

TEST(HtmlViewer, BadMotionOrPathLeavesThePreviousFile) {
  TempDir dir;
  const auto out = dir / "v.html";
  test::write_text(out, "previous");
  auto bad = fixtures::fixture_motion(30, 30);
  bad.lengths = {10, 10};
  EXPECT_THROW(write_html_viewer(out, bad), Error);
  bad = fixtures::fixture_motion(30, 30);
  bad.joints[100] = std::nan("");
  EXPECT_THROW(write_html_viewer(out, bad), Error);
  EXPECT_EQ(read_text(out), "previous");
  EXPECT_THROW(write_html_viewer(dir / "no-such-dir" / "v.html", fixtures::fixture_motion(30, 30)), Error);
  for (const auto& e : fs::directory_iterator(dir.path())) EXPECT_EQ(e.path().filename(), "v.html");
}

// ---- the real client

struct ChromiumRun {
  int status = -1;
  std::vector<std::string> console;  // the messages of the page's console lines
  std::string log;
};

ChromiumRun run_chromium(const fs::path& html, const fs::path& png, int w, int h, const TempDir& dir) {
  const auto profile = dir / "profile";
  fs::create_directories(profile);
  const auto err = dir / "chromium.log";
  std::ostringstream cmd;
  cmd << "timeout 120 chromium --headless=new --no-sandbox --disable-gpu --disable-quic --no-first-run"
      << " --disable-background-networking --disable-component-update --disable-sync --disable-dev-shm-usage"
      << " --enable-unsafe-swiftshader --enable-logging=stderr --user-data-dir='" << profile.string() << "'"
      << " --window-size=" << w << "," << h << " --screenshot='" << png.string() << "'"
      << " 'file://" << fs::absolute(html).string() << "' >/dev/null 2>'" << err.string() << "'";
  ChromiumRun r;
  teach::test::run_command(cmd.str(), &r.status);
  r.log = fs::exists(err) ? read_text(err) : "";
  std::istringstream in(r.log);
  const std::regex line(":CONSOLE[:(][^\\]]*\\] \"(.*)\", source: ");
  for (std::string l; std::getline(in, l);) {
    std::smatch mm;
    if (std::regex_search(l, mm, line)) r.console.push_back(mm[1]);
  }
  return r;
}

bool chromium_present() {
  int st = 0;
  teach::test::run_command("command -v chromium >/dev/null 2>&1", &st);
  return st == 0;
}

TEST(HtmlViewerChromium, RendersTheFigureWithNoConsoleErrors) {
  ASSERT_TRUE(chromium_present()) << "Debian's chromium is not installed (scripts/setup.sh installs it)";
  TempDir dir;
  const auto html = dir / "viewer.html";
  const auto png = dir / "shot.png";
  write_html_viewer(html, fixtures::fixture_motion(90, 30));
  const auto r = run_chromium(html, png, 960, 720, dir);
  ASSERT_EQ(r.status, 0) << r.log;
  ASSERT_TRUE(fs::exists(png)) << r.log;

  bool ready = false;
  for (const auto& c : r.console) {
    if (c == "teach-viewer: ready 90 frames") {
      ready = true;
      continue;
    }
    // SwiftShader's performance notes about read-backs for the screenshot are not page errors.
    if (c.find("GL Driver Message") != std::string::npos && c.find("Performance") != std::string::npos) continue;
    ADD_FAILURE() << "unexpected console message: " << c;
  }
  EXPECT_TRUE(ready) << r.log;

  // The background is #e9edf2; above the control panel only the 3D canvas, the caption and a
  // small label are drawn. The figure's blue (left) and orange (right) limbs must be there.
  const auto st = teach::test::png_stats(png, 0xe9edf2, 80, 720 - 150);
  EXPECT_EQ(st.width, 960);
  EXPECT_EQ(st.height, 720);
  EXPECT_GT(st.differ, 2000) << "blank canvas";
  EXPECT_GT(st.bluish, 300) << "no left limbs";
  EXPECT_GT(st.orange, 300) << "no right limbs";
}

// The DOM after the page ran (Chromium's --dump-dom), for the URL `file://html + suffix`.
std::string dump_dom(const fs::path& html, const std::string& suffix, const std::string& extra, const TempDir& dir) {
  const auto profile = dir / ("profile-dom" + std::to_string(std::hash<std::string>{}(suffix + extra)));
  fs::create_directories(profile);
  int st = 0;
  const std::string out = teach::test::run_command(
      "timeout 120 chromium --headless=new --no-sandbox --disable-gpu --disable-quic --no-first-run"
      " --disable-background-networking --disable-component-update --disable-sync --disable-dev-shm-usage"
      " --enable-unsafe-swiftshader --window-size=800,600 --user-data-dir='" +
          profile.string() + "' " + extra + " --dump-dom 'file://" + fs::absolute(html).string() + suffix +
          "' 2>/dev/null",
      &st);
  EXPECT_EQ(st, 0);
  return out;
}

std::string between(const std::string& s, const std::string& open, const std::string& close) {
  const size_t a = s.find(open);
  if (a == std::string::npos) return "<none>";
  const size_t b = s.find(close, a + open.size());
  return s.substr(a + open.size(), b - a - open.size());
}

TEST(HtmlViewerChromium, CaptionTimelineAndClockFollowTheFrame) {
  ASSERT_TRUE(chromium_present()) << "Debian's chromium is not installed (scripts/setup.sh installs it)";
  TempDir dir;
  const auto html = dir / "viewer.html";
  write_html_viewer(html, fixtures::fixture_motion(90, 30));
  // Opened paused at frame 60 (in the second action) and at frame 10 (in the first).
  std::string dom = dump_dom(html, "#frame=60&paused", "", dir);
  EXPECT_EQ(between(dom, "<span class=\"step\">", "</span>"), "2 / 2");
  EXPECT_EQ(between(dom, "<span class=\"text\">", "</span>"), "turn and squat");
  EXPECT_EQ(between(dom, "<span id=\"time\">", "</span>"), "2.00 / 3.00 s");
  EXPECT_NE(dom.find("<div class=\"seg\" title=\"walk forward (1.50 s)\" style=\"flex-grow: 45;\">"),
            std::string::npos);
  EXPECT_NE(dom.find("<div class=\"seg active\" title=\"turn and squat (1.50 s)\" style=\"flex-grow: 45;\">"),
            std::string::npos);
  EXPECT_EQ(between(dom, "<button id=\"play\" type=\"button\" title=\"", "\""), "Play (space)");
  dom = dump_dom(html, "#t=0.5&paused", "", dir);
  EXPECT_EQ(between(dom, "<span class=\"text\">", "</span>"), "walk forward");
  EXPECT_EQ(between(dom, "<span id=\"time\">", "</span>"), "0.50 / 3.00 s");
  EXPECT_NE(dom.find("<div class=\"seg active\" title=\"walk forward (1.50 s)\" style=\"flex-grow: 45;\">"),
            std::string::npos);
  // Playing: after 2 s of virtual time the clock has moved on from 0.
  dom = dump_dom(html, "", "--virtual-time-budget=2000", dir);
  const std::string clock = between(dom, "<span id=\"time\">", " / 3.00 s</span>");
  ASSERT_NE(clock, "<none>");
  EXPECT_GT(std::stod(clock), 0.0) << clock;
}

TEST(HtmlViewerChromium, ABrokenPageIsCaught) {
  // The same check on a page whose motion JSON is corrupt: the page must say so (an error line,
  // no ready line), which is what makes the test above able to fail.
  ASSERT_TRUE(chromium_present()) << "Debian's chromium is not installed (scripts/setup.sh installs it)";
  TempDir dir;
  std::string html = html_viewer(fixtures::fixture_motion(30, 30));
  const size_t a = html.find(kJsonOpen);
  ASSERT_NE(a, std::string::npos);
  html.insert(a + kJsonOpen.size(), "{oops");
  const auto path = dir / "broken.html";
  test::write_text(path, html);
  const auto r = run_chromium(path, dir / "shot.png", 640, 480, dir);
  bool error = false, ready = false;
  for (const auto& c : r.console) {
    error |= c.rfind("teach-viewer: error", 0) == 0;
    ready |= c.rfind("teach-viewer: ready", 0) == 0;
  }
  EXPECT_TRUE(error) << r.log;
  EXPECT_FALSE(ready);
}

}  // namespace
}  // namespace teach::io
