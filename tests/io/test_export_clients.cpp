// Real clients on the exports (issue 6), no mocks:
// - the Khronos glTF validator (npm gltf-validator, pinned in third_party/npm, run by
//   tests/ref/validate_gltf.mjs under node) reports no errors and no warnings on our GLB, and
//   does report an error on a corrupted copy (the harness can fail);
// - Debian's Blender imports our BVH (metres and centimetres) and GLB headless with its stock
//   importers (tests/ref/blender_check.py): frame count, bone names and the world position of
//   every joint at three frames match the motion's joints.
// Needs node + scripts/setup_npm.sh's cache, and Debian's `blender` (scripts/setup.sh).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <set>

#include "motion_fixture.h"
#include "teach/body/skeleton.h"
#include "teach/io/bvh_export.h"
#include "teach/io/gltf_export.h"
#include "test_util.h"

namespace teach::io {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using teach::test::TempDir;

std::string quote(const fs::path& p) { return "'" + p.string() + "'"; }

json run_validator(const fs::path& glb) {
  int status = 0;
  const std::string cmd = "node " + quote(test::source_path("tests/ref/validate_gltf.mjs")) + " " + quote(glb);
  const std::string out = test::run_command(cmd, &status);
  EXPECT_EQ(status, 0) << cmd << "\n" << out;
  return json::parse(out);
}

TEST(ExportClients, KhronosValidatorReportsNoErrorsOrWarnings) {
  TempDir dir;
  write_glb(dir / "fixture.glb", fixtures::fixture_motion(90, 30));
  const auto t0 = std::chrono::steady_clock::now();
  const json report = run_validator(dir / "fixture.glb");
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  RecordProperty("validator_seconds", std::to_string(secs));
  EXPECT_EQ(report.at("numErrors").get<int>(), 0) << report.dump(1);
  EXPECT_EQ(report.at("numWarnings").get<int>(), 0) << report.dump(1);
  std::printf("validator: %d errors, %d warnings, %d infos, %d hints (%.2f s)\n", report.at("numErrors").get<int>(),
              report.at("numWarnings").get<int>(), report.at("numInfos").get<int>(), report.at("numHints").get<int>(),
              secs);
}

TEST(ExportClients, KhronosValidatorCatchesACorruptedGlb) {
  // The same file with the second key time (1/30 s) overwritten by 5 s in the binary chunk:
  // the key times no longer increase, which the validator must count as an error.
  TempDir dir;
  std::string bytes = glb_bytes(fixtures::fixture_motion(20, 30));
  const float keys[3] = {0.0f, float(1.0 / 30), float(2.0 / 30)};
  const auto at = bytes.find(std::string(reinterpret_cast<const char*>(keys), sizeof keys));
  ASSERT_NE(at, std::string::npos);
  const float late = 5.0f;
  bytes.replace(at + sizeof(float), sizeof late, reinterpret_cast<const char*>(&late), sizeof late);
  test::write_text(dir / "bad.glb", bytes);
  const json report = run_validator(dir / "bad.glb");
  EXPECT_GE(report.at("numErrors").get<int>(), 1) << report.dump(1);
  std::set<std::string> codes;
  for (const auto& msg : report.at("messages")) codes.insert(msg.at("code").get<std::string>());
  EXPECT_TRUE(codes.count("ACCESSOR_ANIMATION_INPUT_NON_INCREASING")) << report.dump(1);
}

json run_blender(const std::string& args) {
  int status = 0;
  const std::string cmd = "blender -b --factory-startup --python-exit-code 1 --python " +
                          quote(test::source_path("tests/ref/blender_check.py")) + " -- " + args + " 2>&1";
  const std::string out = test::run_command(cmd, &status);
  EXPECT_EQ(status, 0) << cmd << "\n" << out;
  const std::string tag = "TEACH_BLENDER_JSON ";
  const auto at = out.rfind(tag);
  if (at == std::string::npos) {
    ADD_FAILURE() << "no report from Blender: " << cmd << "\n" << out;
    return json::object();
  }
  return json::parse(out.substr(at + tag.size(), out.find('\n', at) - at - tag.size()));
}

// Largest distance between the bone heads Blender reports at `frame` and the motion's joints
// at `row` (times `scale`), in Blender's world: Z-up, which is teach's world again (the
// importers map a Y-up (x, y, z) to (x, -z, y), undoing kZupToYup).
double max_position_error(const json& positions, int frame, const body::MotionResult& m, int64_t row, double scale) {
  const json& at = positions.at(std::to_string(frame));
  double worst = 0;
  for (int j = 0; j < 22; ++j) {
    const std::string name(body::kJointNames[size_t(j)]);
    if (!at.contains(name)) {
      ADD_FAILURE() << "Blender has no bone " << name;
      return 1e9;
    }
    const auto p = m.joint(row, j);
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double d = at.at(name).at(size_t(k)).get<double>() - scale * p[size_t(k)];
      d2 += d * d;
    }
    worst = std::max(worst, std::sqrt(d2));
  }
  return worst;
}

std::set<std::string> smpl_names() {
  std::set<std::string> s;
  for (auto n : body::kJointNames) s.insert(std::string(n));
  return s;
}

// Tolerance of Blender's positions: 1e-4 m (0.1 mm). Blender computes in float32 and the GLB
// stores float32; the BVH text holds 6 decimals.
constexpr double kBlenderTol = 1e-4;

TEST(ExportClients, BlenderImportsBvhAndGlb) {
  TempDir dir;
  const body::MotionResult m = fixtures::fixture_motion(90, 30);
  write_smpl_bvh(dir / "m.bvh", m, 1.0);
  write_glb(dir / "m.glb", m);
  // Rows 0, 45 and 89. BVH: Blender frame f shows data row f - 1 (import frame_start 1); glTF:
  // key times become frames time * fps, from frame 0.
  const auto t0 = std::chrono::steady_clock::now();
  const json r = run_blender("--bvh " + quote(dir / "m.bvh") + " --bvh-frames 1,46,90 --glb " + quote(dir / "m.glb") +
                             " --glb-frames 0,45,89 --fps 30");
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r.contains("bvh") && r.contains("glb")) << r.dump();

  const json& bvh = r["bvh"];
  EXPECT_EQ(bvh.at("frames").get<int>(), 90);
  EXPECT_EQ(bvh.at("frame_start").get<int>(), 1);
  EXPECT_DOUBLE_EQ(bvh.at("fps").get<double>(), 30.0);
  const auto bvh_bones = bvh.at("bones").get<std::vector<std::string>>();
  EXPECT_EQ(bvh_bones.size(), 22u);
  EXPECT_EQ(std::set<std::string>(bvh_bones.begin(), bvh_bones.end()), smpl_names());
  double bvh_err = 0;
  for (int row : {0, 45, 89})
    bvh_err = std::max(bvh_err, max_position_error(bvh.at("positions"), row + 1, m, row, 1.0));
  EXPECT_LT(bvh_err, kBlenderTol);

  const json& glb = r["glb"];
  EXPECT_EQ(glb.at("frames").get<int>(), 90);
  EXPECT_EQ(glb.at("frame_start").get<int>(), 0);
  const auto glb_bones = glb.at("bones").get<std::vector<std::string>>();
  EXPECT_EQ(glb_bones.size(), 22u);
  EXPECT_EQ(std::set<std::string>(glb_bones.begin(), glb_bones.end()), smpl_names());
  double glb_err = 0;
  for (int row : {0, 45, 89}) glb_err = std::max(glb_err, max_position_error(glb.at("positions"), row, m, row, 1.0));
  EXPECT_LT(glb_err, kBlenderTol);
  ASSERT_EQ(glb.at("meshes").size(), 1u) << glb.dump();
  EXPECT_TRUE(glb["meshes"][0].at("skinned").get<bool>());
  EXPECT_GT(glb["meshes"][0].at("vertices").get<int>(), 0);
  EXPECT_EQ(glb.at("empties"), json({"action 1: walk forward", "action 2: turn and squat"}));

  std::printf("blender (%.1f s): BVH %d frames, %zu bones, max |d| %.2e m; GLB %d frames, %zu bones, max |d| %.2e m\n",
              secs, bvh.at("frames").get<int>(), bvh_bones.size(), bvh_err, glb.at("frames").get<int>(),
              glb_bones.size(), glb_err);
  RecordProperty("blender_seconds", std::to_string(secs));
}

TEST(ExportClients, BlenderImportsCentimetreBvh) {
  TempDir dir;
  const body::MotionResult m = fixtures::fixture_motion(30, 30);
  write_smpl_bvh(dir / "cm.bvh", m, 100.0);
  // Imported with global_scale 0.01, the centimetre file lands in metres.
  const json r = run_blender("--bvh " + quote(dir / "cm.bvh") + " --bvh-frames 1,30 --bvh-scale 0.01");
  ASSERT_TRUE(r.contains("bvh")) << r.dump();
  EXPECT_EQ(r["bvh"].at("frames").get<int>(), 30);
  double err = 0;
  for (int row : {0, 29}) err = std::max(err, max_position_error(r["bvh"].at("positions"), row + 1, m, row, 1.0));
  EXPECT_LT(err, kBlenderTol);
  std::printf("blender cm BVH: max |d| %.2e m\n", err);
}

}  // namespace
}  // namespace teach::io
