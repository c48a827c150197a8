// GLB export: the file parsed back with tinygltf; forward kinematics over the written node
// hierarchy and animation keys reproduces C * joints, the skin moves each bone's box with its
// joints, the structure (names, hierarchy, skin, times, extras, markers) is as documented, and
// failures leave no partial file.
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "io/export_test_util.h"
#include "motion_fixture.h"
#include "teach/body/skeleton.h"
#include "teach/core/error.h"
#include "teach/io/gltf_export.h"
#include "test_util.h"

namespace teach::io {
namespace {

namespace fs = std::filesystem;
using teach::test::TempDir;

tinygltf::Model load(const fs::path& p) {
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  const bool ok = loader.LoadBinaryFromFile(&model, &err, &warn, p.string());
  EXPECT_TRUE(ok) << err;
  EXPECT_EQ(warn, "");
  return model;
}

// An accessor's values as doubles, `n` components per element (tightly packed views only, as
// the exporter writes them).
template <typename T>
std::vector<double> read_as(const tinygltf::Model& model, int accessor, size_t n) {
  const auto& acc = model.accessors.at(size_t(accessor));
  const auto& view = model.bufferViews.at(size_t(acc.bufferView));
  EXPECT_EQ(view.byteStride, 0u);
  const auto& data = model.buffers.at(size_t(view.buffer)).data;
  const size_t start = view.byteOffset + acc.byteOffset;
  EXPECT_LE(start + acc.count * n * sizeof(T), data.size());
  std::vector<double> out(acc.count * n);
  for (size_t i = 0; i < out.size(); ++i) {
    T v;
    std::memcpy(&v, data.data() + start + i * sizeof(T), sizeof(T));
    out[i] = double(v);
  }
  return out;
}

std::vector<double> read_floats(const tinygltf::Model& model, int accessor, size_t n) {
  EXPECT_EQ(model.accessors.at(size_t(accessor)).componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
  return read_as<float>(model, accessor, n);
}

// Column-major 4x4 transforms.
using M4 = std::array<double, 16>;
M4 mul(const M4& a, const M4& b) {
  M4 r{};
  for (int c = 0; c < 4; ++c)
    for (int rr = 0; rr < 4; ++rr)
      for (int k = 0; k < 4; ++k) r[size_t(c * 4 + rr)] += a[size_t(k * 4 + rr)] * b[size_t(c * 4 + k)];
  return r;
}
M4 trs(const std::vector<double>& t, const std::vector<double>& q) {
  const double x = q.empty() ? 0 : q[0], y = q.empty() ? 0 : q[1], z = q.empty() ? 0 : q[2], w = q.empty() ? 1 : q[3];
  M4 m{1 - 2 * (y * y + z * z),
       2 * (x * y + z * w),
       2 * (x * z - y * w),
       0,
       2 * (x * y - z * w),
       1 - 2 * (x * x + z * z),
       2 * (y * z + x * w),
       0,
       2 * (x * z + y * w),
       2 * (y * z - x * w),
       1 - 2 * (x * x + y * y),
       0,
       0,
       0,
       0,
       1};
  if (!t.empty()) {
    m[12] = t[0];
    m[13] = t[1];
    m[14] = t[2];
  }
  return m;
}
Vec3 apply(const M4& m, const Vec3& p) {
  return {m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12], m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13],
          m[2] * p.x + m[6] * p.y + m[10] * p.z + m[14]};
}

// Node world transforms at animation key `t`: every node's local TRS, overridden by the
// animation's channels at that key, composed down the node hierarchy from the scene roots.
std::vector<M4> world_at_key(const tinygltf::Model& model, size_t t) {
  const size_t n = model.nodes.size();
  std::vector<std::vector<double>> tr(n), rot(n);
  for (size_t i = 0; i < n; ++i) {
    EXPECT_TRUE(model.nodes[i].matrix.empty());
    EXPECT_TRUE(model.nodes[i].scale.empty());
    tr[i] = model.nodes[i].translation;
    rot[i] = model.nodes[i].rotation;
  }
  const auto& anim = model.animations.at(0);
  for (const auto& ch : anim.channels) {
    const auto& s = anim.samplers.at(size_t(ch.sampler));
    const size_t k = ch.target_path == "rotation" ? 4 : 3;
    EXPECT_NE(ch.target_path, "scale");
    const auto v = read_floats(model, s.output, k);
    std::vector<double> key(v.begin() + long(t * k), v.begin() + long((t + 1) * k));
    (ch.target_path == "rotation" ? rot : tr)[size_t(ch.target_node)] = key;
  }
  std::vector<M4> world(n);
  std::vector<bool> done(n, false);
  auto visit = [&](auto&& self, int node, const M4& parent) -> void {
    EXPECT_FALSE(done[size_t(node)]) << "node " << node << " reached twice";
    done[size_t(node)] = true;
    world[size_t(node)] = mul(parent, trs(tr[size_t(node)], rot[size_t(node)]));
    for (int c : model.nodes[size_t(node)].children) self(self, c, world[size_t(node)]);
  };
  const M4 id = trs({}, {});
  for (int root : model.scenes.at(0).nodes) visit(visit, root, id);
  return world;
}

TEST(GltfExport, NodeHierarchyFkMatchesJoints) {
  TempDir dir;
  const body::MotionResult m = fixtures::fixture_motion(90, 30);
  write_glb(dir / "m.glb", m);
  const auto model = load(dir / "m.glb");
  ASSERT_GE(model.nodes.size(), 22u);
  for (int j = 0; j < 22; ++j) EXPECT_EQ(model.nodes[size_t(j)].name, body::kJointNames[size_t(j)]);
  // Parents as SMPL's.
  for (size_t i = 0; i < model.nodes.size(); ++i)
    for (int c : model.nodes[i].children) {
      ASSERT_LT(c, 22);
      EXPECT_EQ(body::kParents[size_t(c)], int(i)) << model.nodes[size_t(c)].name;
    }
  double worst = 0;
  for (size_t t = 0; t < size_t(m.frames); ++t) {
    const auto world = world_at_key(model, t);
    for (int j = 0; j < 22; ++j) {
      const Vec3 got = apply(world[size_t(j)], {});
      worst = std::max(worst, norm(got - test::yup_joint(m, int64_t(t), j)));
    }
  }
  RecordProperty("max_fk_error_m", std::to_string(worst));
  EXPECT_LT(worst, 1e-5);
}

TEST(GltfExport, SkinMovesEachBoneBoxWithItsJoints) {
  TempDir dir;
  const body::MotionResult m = fixtures::fixture_motion(40, 30);
  write_glb(dir / "m.glb", m);
  const auto model = load(dir / "m.glb");
  ASSERT_EQ(model.skins.size(), 1u);
  const auto& skin = model.skins[0];
  ASSERT_EQ(skin.joints.size(), 22u);
  for (int j = 0; j < 22; ++j) EXPECT_EQ(skin.joints[size_t(j)], j);
  const auto ibm = read_floats(model, skin.inverseBindMatrices, 16);
  ASSERT_EQ(ibm.size(), 22u * 16);
  // The skinned mesh node: at the scene root, untransformed.
  int body_node = -1;
  for (size_t i = 0; i < model.nodes.size(); ++i)
    if (model.nodes[i].skin == 0) body_node = int(i);
  ASSERT_GE(body_node, 0);
  EXPECT_EQ(model.nodes[size_t(body_node)].mesh, 0);
  EXPECT_TRUE(model.nodes[size_t(body_node)].translation.empty());
  ASSERT_EQ(model.meshes.size(), 1u);
  ASSERT_EQ(model.meshes[0].primitives.size(), 1u);
  const auto& prim = model.meshes[0].primitives[0];
  ASSERT_GE(prim.material, 0);
  const auto pos = read_floats(model, prim.attributes.at("POSITION"), 3);
  const auto weights = read_floats(model, prim.attributes.at("WEIGHTS_0"), 4);
  const auto joints = read_as<uint8_t>(model, prim.attributes.at("JOINTS_0"), 4);
  const size_t nv = pos.size() / 3;
  // One box (24 vertices) per bone: bones 1..21 in joint order, then the five leaf tips.
  ASSERT_EQ(nv, 24u * 26);
  for (size_t v = 0; v < nv; ++v) {
    EXPECT_EQ(weights[v * 4], 1.0);
    EXPECT_EQ(weights[v * 4 + 1] + weights[v * 4 + 2] + weights[v * 4 + 3], 0.0);
  }
  double worst = 0;
  for (size_t t : {size_t(0), size_t(17), size_t(39)}) {
    const auto world = world_at_key(model, t);
    for (int bone = 1; bone < 22; ++bone) {
      const int par = body::kParents[size_t(bone)];
      Vec3 centroid{};
      for (size_t v = size_t(bone - 1) * 24; v < size_t(bone) * 24; ++v) {
        const int j = int(joints[v * 4]);
        EXPECT_EQ(j, par) << "bone " << bone;
        M4 inv;
        std::copy(ibm.begin() + long(j * 16), ibm.begin() + long(j * 16 + 16), inv.begin());
        centroid =
            centroid + (1.0 / 24) * apply(mul(world[size_t(j)], inv), {pos[v * 3], pos[v * 3 + 1], pos[v * 3 + 2]});
      }
      const Vec3 mid = 0.5 * (test::yup_joint(m, int64_t(t), par) + test::yup_joint(m, int64_t(t), bone));
      worst = std::max(worst, norm(centroid - mid));
    }
  }
  EXPECT_LT(worst, 1e-5);
}

TEST(GltfExport, AnimationKeysAndExtras) {
  TempDir dir;
  const body::MotionResult m = fixtures::fixture_motion(45, 25);
  write_glb(dir / "m.glb", m);
  const auto model = load(dir / "m.glb");
  EXPECT_EQ(model.asset.version, "2.0");
  ASSERT_EQ(model.animations.size(), 1u);
  const auto& anim = model.animations[0];
  ASSERT_EQ(anim.channels.size(), 23u);  // 22 rotations + the pelvis translation
  int rotations = 0, translations = 0;
  for (const auto& ch : anim.channels) {
    if (ch.target_path == "rotation") ++rotations;
    if (ch.target_path == "translation") {
      ++translations;
      EXPECT_EQ(ch.target_node, 0);
    }
    const auto& s = anim.samplers.at(size_t(ch.sampler));
    EXPECT_EQ(s.interpolation, "LINEAR");
    const auto times = read_floats(model, s.input, 1);
    ASSERT_EQ(times.size(), 45u);
    for (size_t t = 0; t < times.size(); ++t) EXPECT_FLOAT_EQ(float(times[t]), float(double(t) / 25.0));
    if (ch.target_path == "rotation") {
      const auto q = read_floats(model, s.output, 4);
      for (size_t t = 0; t < 45; ++t) {
        const double n2 = q[t * 4] * q[t * 4] + q[t * 4 + 1] * q[t * 4 + 1] + q[t * 4 + 2] * q[t * 4 + 2] +
                          q[t * 4 + 3] * q[t * 4 + 3];
        EXPECT_NEAR(n2, 1.0, 1e-6);
        if (t > 0) {  // consecutive keys in one hemisphere
          double d = 0;
          for (size_t k = 0; k < 4; ++k) d += q[t * 4 + k] * q[(t - 1) * 4 + k];
          EXPECT_GT(d, 0);
        }
      }
    }
  }
  EXPECT_EQ(rotations, 22);
  EXPECT_EQ(translations, 1);

  for (const tinygltf::Value* extras : {&model.scenes.at(0).extras, &anim.extras}) {
    ASSERT_TRUE(extras->IsObject());
    EXPECT_EQ(extras->Get("fps").GetNumberAsDouble(), 25.0);
    EXPECT_EQ(extras->Get("frames").GetNumberAsInt(), 45);
    const auto& actions = extras->Get("actions");
    ASSERT_TRUE(actions.IsArray());
    ASSERT_EQ(actions.ArrayLen(), 2u);
    EXPECT_EQ(actions.Get(0).Get("text").Get<std::string>(), "walk forward");
    EXPECT_EQ(actions.Get(0).Get("start_frame").GetNumberAsInt(), 0);
    EXPECT_EQ(actions.Get(0).Get("end_frame").GetNumberAsInt(), 22);
    EXPECT_EQ(actions.Get(1).Get("text").Get<std::string>(), "turn and squat");
    EXPECT_EQ(actions.Get(1).Get("start_frame").GetNumberAsInt(), 22);
    EXPECT_EQ(actions.Get(1).Get("end_frame").GetNumberAsInt(), 45);
    EXPECT_DOUBLE_EQ(actions.Get(1).Get("start_s").GetNumberAsDouble(), 22 / 25.0);
    EXPECT_DOUBLE_EQ(actions.Get(1).Get("end_s").GetNumberAsDouble(), 45 / 25.0);
  }
  // Marker nodes at the scene root, on the ground under the pelvis at each action's start.
  std::vector<std::string> markers;
  for (int n : model.scenes.at(0).nodes) {
    const auto& node = model.nodes[size_t(n)];
    if (node.name.rfind("action ", 0) != 0) continue;
    markers.push_back(node.name);
    const int64_t start = node.extras.Get("start_frame").GetNumberAsInt();
    const Vec3 pelvis = test::yup_joint(m, start, 0);
    ASSERT_EQ(node.translation.size(), 3u);
    EXPECT_NEAR(node.translation[0], pelvis.x, 1e-12);
    EXPECT_EQ(node.translation[1], 0.0);
    EXPECT_NEAR(node.translation[2], pelvis.z, 1e-12);
  }
  EXPECT_EQ(markers, (std::vector<std::string>{"action 1: walk forward", "action 2: turn and squat"}));
}

TEST(GltfExport, OneFrameAndNoTexts) {
  body::MotionResult m = fixtures::fixture_motion(1, 30);
  m.texts.clear();
  m.lengths.clear();
  TempDir dir;
  write_glb(dir / "one.glb", m);
  const auto model = load(dir / "one.glb");
  EXPECT_EQ(model.scenes.at(0).extras.Get("actions").ArrayLen(), 0u);
  const auto world = world_at_key(model, 0);
  for (int j = 0; j < 22; ++j) EXPECT_LT(norm(apply(world[size_t(j)], {}) - test::yup_joint(m, 0, j)), 1e-5);
}

TEST(GltfExport, TextsAreStoredVerbatim) {
  body::MotionResult m = fixtures::fixture_motion(20, 30);
  m.texts = {"say \"hi\", then wave \\ bow", "sit down — slowly\tüber"};
  TempDir dir;
  write_glb(dir / "t.glb", m);
  const auto model = load(dir / "t.glb");
  const auto& actions = model.scenes.at(0).extras.Get("actions");
  EXPECT_EQ(actions.Get(0).Get("text").Get<std::string>(), m.texts[0]);
  EXPECT_EQ(actions.Get(1).Get("text").Get<std::string>(), m.texts[1]);
}

void expect_write_error(const fs::path& path, const body::MotionResult& m, const std::string& needle) {
  teach::test::expect_write_error(
      path, [&] { write_glb(path, m); }, needle);
}

using teach::test::entries;

TEST(GltfExport, BadMotionsAreOneLineErrorsAndWriteNothing) {
  TempDir dir;
  const fs::path out = dir / "bad.glb";
  const body::MotionResult good = fixtures::fixture_motion(10, 30);
  body::MotionResult m = good;
  m.frames = 0;
  m.rots.clear();
  m.transl.clear();
  m.joints.clear();
  m.lengths = {0, 0};
  expect_write_error(out, m, "no frames");
  m = good;
  m.fps = -30;
  expect_write_error(out, m, "fps");
  m = good;
  m.rots.resize(m.rots.size() - 9);
  expect_write_error(out, m, "do not match");
  m = good;
  m.joints[7] = std::numeric_limits<double>::infinity();
  expect_write_error(out, m, "non-finite");
  m = good;
  m.texts.push_back("extra");
  expect_write_error(out, m, "one length per text");
  m = good;
  m.lengths = {15, -5};
  expect_write_error(out, m, "negative");
  EXPECT_EQ(entries(dir.path()), 0u);
}

TEST(GltfExport, FailedWritesLeaveNoPartialFile) {
  TempDir dir;
  const body::MotionResult m = fixtures::fixture_motion(10, 30);
  EXPECT_THROW(write_glb(dir / "missing" / "m.glb", m), teach::Error);
  EXPECT_FALSE(fs::exists(dir / "missing"));
  fs::create_directory(dir / "taken.glb");
  EXPECT_THROW(write_glb(dir / "taken.glb", m), teach::Error);
  EXPECT_EQ(entries(dir.path()), 1u);
  test::write_text(dir / "old.glb", "previous contents");
  body::MotionResult bad = m;
  bad.fps = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(write_glb(dir / "old.glb", bad), teach::Error);
  EXPECT_EQ(test::read_text(dir / "old.glb"), "previous contents");
  write_glb(dir / "old.glb", m);
  EXPECT_EQ(test::read_text(dir / "old.glb").substr(0, 4), "glTF");
  EXPECT_EQ(entries(dir.path()), 2u);
}

}  // namespace
}  // namespace teach::io
