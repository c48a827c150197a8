// The teach_gltf plugin: the GLB bytes of teach/io/gltf_export.h, written with tinygltf.
#include "teach/io/gltf_export.h"

namespace teach::io {
std::string glb_bytes_tinygltf(const body::MotionResult& m);
}

#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <sstream>
#include <vector>

#include "teach/body/skeleton.h"
#include "teach/core/atomic_file.h"
#include "teach/core/error.h"
#include "teach/io/smpl_rig.h"

namespace teach::io {
namespace {

constexpr int kJ = body::kNumJoints;
constexpr int kArrayBuffer = 34962;  // bufferView targets
constexpr int kElementArrayBuffer = 34963;

// Unit quaternion (x, y, z, w) of a rotation matrix (Shepperd's method: the largest of
// w, x, y, z is taken from the diagonal, the others from the off-diagonal sums).
std::array<double, 4> quaternion(const Mat3& m) {
  std::array<double, 4> q;  // x y z w
  const double tr = m(0, 0) + m(1, 1) + m(2, 2);
  if (tr > 0) {
    const double s = 2 * std::sqrt(tr + 1);
    q = {(m(2, 1) - m(1, 2)) / s, (m(0, 2) - m(2, 0)) / s, (m(1, 0) - m(0, 1)) / s, s / 4};
  } else if (m(0, 0) > m(1, 1) && m(0, 0) > m(2, 2)) {
    const double s = 2 * std::sqrt(1 + m(0, 0) - m(1, 1) - m(2, 2));
    q = {s / 4, (m(0, 1) + m(1, 0)) / s, (m(0, 2) + m(2, 0)) / s, (m(2, 1) - m(1, 2)) / s};
  } else if (m(1, 1) > m(2, 2)) {
    const double s = 2 * std::sqrt(1 + m(1, 1) - m(0, 0) - m(2, 2));
    q = {(m(0, 1) + m(1, 0)) / s, s / 4, (m(1, 2) + m(2, 1)) / s, (m(0, 2) - m(2, 0)) / s};
  } else {
    const double s = 2 * std::sqrt(1 + m(2, 2) - m(0, 0) - m(1, 1));
    q = {(m(0, 2) + m(2, 0)) / s, (m(1, 2) + m(2, 1)) / s, s / 4, (m(1, 0) - m(0, 1)) / s};
  }
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (double& v : q) v /= n;
  return q;
}

// Appends typed data to the one buffer as its own 4-byte aligned bufferView and adds an
// accessor over it; returns the accessor index.
class Packer {
 public:
  explicit Packer(tinygltf::Model& model) : model_(model) { model_.buffers.resize(1); }

  template <typename T>
  int add(const std::vector<T>& data, int component_type, int type, size_t count, int target, bool with_bounds,
          const std::string& name) {
    auto& bytes = model_.buffers[0].data;
    while (bytes.size() % 4) bytes.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = bytes.size();
    view.byteLength = data.size() * sizeof(T);
    view.target = target;
    view.name = name;
    const size_t at = bytes.size();
    bytes.resize(at + view.byteLength);
    std::memcpy(bytes.data() + at, data.data(), view.byteLength);
    model_.bufferViews.push_back(view);

    tinygltf::Accessor acc;
    acc.bufferView = int(model_.bufferViews.size()) - 1;
    acc.componentType = component_type;
    acc.type = type;
    acc.count = count;
    acc.name = name;
    if (with_bounds) {
      const size_t n = data.size() / count;
      acc.minValues.assign(n, 0);
      acc.maxValues.assign(n, 0);
      for (size_t i = 0; i < count; ++i)
        for (size_t k = 0; k < n; ++k) {
          const double v = double(data[i * n + k]);
          if (i == 0 || v < acc.minValues[k]) acc.minValues[k] = v;
          if (i == 0 || v > acc.maxValues[k]) acc.maxValues[k] = v;
        }
    }
    model_.accessors.push_back(acc);
    return int(model_.accessors.size()) - 1;
  }

  void finish() {
    auto& bytes = model_.buffers[0].data;
    while (bytes.size() % 4) bytes.push_back(0);
  }

 private:
  tinygltf::Model& model_;
};

// Half the thickness of the box a joint moves (metres).
double box_half_width(int j) {
  switch (j) {
    case body::kPelvis:
      return 0.06;
    case body::kSpine1:
    case body::kSpine2:
    case body::kSpine3:
      return 0.07;
    case body::kLeftHip:
    case body::kRightHip:
      return 0.06;
    case body::kLeftKnee:
    case body::kRightKnee:
      return 0.045;
    case body::kHead:
      return 0.08;
    case body::kLeftAnkle:
    case body::kRightAnkle:
    case body::kLeftFoot:
    case body::kRightFoot:
      return 0.04;
    default:
      return 0.035;
  }
}

struct MeshData {
  std::vector<float> positions, normals, weights;
  std::vector<uint8_t> joints;
  std::vector<uint16_t> indices;
};

// A box around the segment a -> b in the rest pose, every vertex bound to joint `owner`.
void add_box(MeshData& mesh, const Vec3& a, const Vec3& b, double half_width, int owner) {
  const Vec3 d = b - a;
  const double len = norm(d);
  const Vec3 w = (1.0 / len) * d;
  // A helper axis far from w gives the box's other two axes; (u, v, w) is right-handed.
  const Vec3 helper = std::abs(w.x) < 0.6 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  Vec3 u = cross(helper, w);
  u = (1.0 / norm(u)) * u;
  const Vec3 v = cross(w, u);
  const Vec3 c = 0.5 * (a + b);
  const double hu = half_width, hv = half_width, hw = 0.5 * len;
  // Per face: the normal n and tangents s, t with s x t = n, so that the corners
  // (-,-) (+,-) (+,+) (-,+) run counter-clockwise seen from outside.
  struct Face {
    Vec3 n, s, t;
    double hn, hs, ht;
  };
  const Face faces[6] = {
      {u, v, w, hu, hv, hw},        {-1.0 * u, w, v, hu, hw, hv}, {v, w, u, hv, hw, hu},
      {-1.0 * v, u, w, hv, hu, hw}, {w, u, v, hw, hu, hv},        {-1.0 * w, v, u, hw, hv, hu},
  };
  for (const Face& f : faces) {
    const auto base = uint16_t(mesh.positions.size() / 3);
    const double corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    for (const auto& k : corners) {
      const Vec3 p = c + f.hn * f.n + (k[0] * f.hs) * f.s + (k[1] * f.ht) * f.t;
      for (int i = 0; i < 3; ++i) {
        mesh.positions.push_back(float(p[size_t(i)]));
        mesh.normals.push_back(float(f.n[size_t(i)]));
      }
      // One influence; the unused slots hold joint 0 with weight 0 (as the spec asks).
      mesh.joints.insert(mesh.joints.end(), {uint8_t(owner), 0, 0, 0});
      mesh.weights.insert(mesh.weights.end(), {1.0f, 0.0f, 0.0f, 0.0f});
    }
    for (int i : {0, 1, 2, 0, 2, 3}) mesh.indices.push_back(uint16_t(base + i));
  }
}

tinygltf::Value actions_extras(const body::MotionResult& m) {
  tinygltf::Value::Array actions;
  int64_t start = 0;
  for (size_t i = 0; i < m.texts.size(); ++i) {
    const int64_t end = start + m.lengths[i];
    tinygltf::Value::Object a;
    a["text"] = tinygltf::Value(m.texts[i]);
    a["start_frame"] = tinygltf::Value(int(start));
    a["end_frame"] = tinygltf::Value(int(end));
    a["start_s"] = tinygltf::Value(double(start) / m.fps);
    a["end_s"] = tinygltf::Value(double(end) / m.fps);
    actions.emplace_back(std::move(a));
    start = end;
  }
  tinygltf::Value::Object o;
  o["fps"] = tinygltf::Value(m.fps);
  o["frames"] = tinygltf::Value(int(m.frames));
  o["actions"] = tinygltf::Value(std::move(actions));
  return tinygltf::Value(std::move(o));
}

tinygltf::Model build_model(const body::MotionResult& m) {
  body::validate(m);
  for (auto l : m.lengths)
    if (l < 0) throw Error("motion: action lengths must not be negative");
  if (m.frames > (int64_t(1) << 30)) throw Error("glb: too many frames (" + std::to_string(m.frames) + ")");
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = std::string("teach ") + TEACH_VERSION;
  Packer pack(model);

  // Skeleton nodes 0..21 in SMPL order.
  for (int j = 0; j < kJ; ++j) {
    tinygltf::Node n;
    n.name = std::string(body::kJointNames[size_t(j)]);
    const Vec3 o = rig::rest_offset(j);
    n.translation = {o.x, o.y, o.z};
    for (int c = 0; c < kJ; ++c)
      if (body::kParents[size_t(c)] == j) n.children.push_back(c);
    model.nodes.push_back(n);
  }

  // The mesh, bound in the rest pose.
  const auto rest = rig::rest_positions();
  MeshData mesh;
  for (int j = 1; j < kJ; ++j) {
    const int par = body::kParents[size_t(j)];
    add_box(mesh, rest[size_t(par)], rest[size_t(j)], box_half_width(par), par);
  }
  for (int j = 0; j < kJ; ++j)
    if (const auto e = rig::end_site(j)) add_box(mesh, rest[size_t(j)], rest[size_t(j)] + *e, box_half_width(j), j);
  const size_t nv = mesh.positions.size() / 3;
  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  prim.attributes["POSITION"] =
      pack.add(mesh.positions, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, nv, kArrayBuffer, true, "positions");
  prim.attributes["NORMAL"] =
      pack.add(mesh.normals, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, nv, kArrayBuffer, false, "normals");
  prim.attributes["JOINTS_0"] = pack.add(mesh.joints, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_TYPE_VEC4, nv,
                                         kArrayBuffer, false, "joints");
  prim.attributes["WEIGHTS_0"] =
      pack.add(mesh.weights, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, nv, kArrayBuffer, false, "weights");
  prim.indices = pack.add(mesh.indices, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR,
                          mesh.indices.size(), kElementArrayBuffer, false, "indices");
  prim.material = 0;
  tinygltf::Mesh gmesh;
  gmesh.name = "body";
  gmesh.primitives.push_back(prim);
  model.meshes.push_back(gmesh);

  tinygltf::Material mat;
  mat.name = "body";
  mat.pbrMetallicRoughness.baseColorFactor = {0.80, 0.55, 0.35, 1.0};
  mat.pbrMetallicRoughness.metallicFactor = 0.0;
  mat.pbrMetallicRoughness.roughnessFactor = 0.7;
  model.materials.push_back(mat);

  // Skin: the joints' rest globals are pure translations, so each inverse bind matrix is the
  // translation by minus the rest position (column-major).
  std::vector<float> ibm;
  for (int j = 0; j < kJ; ++j) {
    const Vec3 p = rest[size_t(j)];
    const float mtx[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, float(-p.x), float(-p.y), float(-p.z), 1};
    ibm.insert(ibm.end(), mtx, mtx + 16);
  }
  tinygltf::Skin skin;
  skin.name = "smpl";
  skin.skeleton = 0;
  for (int j = 0; j < kJ; ++j) skin.joints.push_back(j);
  skin.inverseBindMatrices =
      pack.add(ibm, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_MAT4, size_t(kJ), 0, false, "inverse_bind");
  model.skins.push_back(skin);

  tinygltf::Node body_node;
  body_node.name = "body";
  body_node.mesh = 0;
  body_node.skin = 0;
  model.nodes.push_back(body_node);
  const int body_index = int(model.nodes.size()) - 1;

  // Animation: one key per frame.
  const size_t T = size_t(m.frames);
  std::vector<float> times(T);
  for (size_t t = 0; t < T; ++t) times[t] = float(double(t) / m.fps);
  const int input = pack.add(times, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, T, 0, true, "times");
  tinygltf::Animation anim;
  anim.name = "motion";
  auto add_channel = [&](int node, const char* path, int output) {
    tinygltf::AnimationSampler s;
    s.input = input;
    s.output = output;
    s.interpolation = "LINEAR";
    anim.samplers.push_back(s);
    tinygltf::AnimationChannel c;
    c.sampler = int(anim.samplers.size()) - 1;
    c.target_node = node;
    c.target_path = path;
    anim.channels.push_back(c);
  };
  std::vector<float> root_t(T * 3);
  for (size_t t = 0; t < T; ++t) {
    const Vec3 p = rig::yup_root_position(m, int64_t(t));
    for (int k = 0; k < 3; ++k) root_t[t * 3 + size_t(k)] = float(p[size_t(k)]);
  }
  add_channel(0, "translation",
              pack.add(root_t, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, T, 0, false, "pelvis_translation"));
  for (int j = 0; j < kJ; ++j) {
    std::vector<float> q(T * 4);
    std::array<double, 4> prev{0, 0, 0, 1};
    for (size_t t = 0; t < T; ++t) {
      auto cur = quaternion(rig::yup_rotation(m, int64_t(t), j));
      // q and -q are the same rotation: keep consecutive keys in one hemisphere so that
      // interpolation between them takes the short way.
      if (cur[0] * prev[0] + cur[1] * prev[1] + cur[2] * prev[2] + cur[3] * prev[3] < 0)
        for (double& v : cur) v = -v;
      for (int k = 0; k < 4; ++k) q[t * 4 + size_t(k)] = float(cur[size_t(k)]);
      prev = cur;
    }
    add_channel(j, "rotation",
                pack.add(q, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, T, 0, false,
                         std::string(body::kJointNames[size_t(j)]) + "_rotation"));
  }
  const tinygltf::Value extras = actions_extras(m);
  anim.extras = extras;
  model.animations.push_back(anim);

  tinygltf::Scene scene;
  scene.name = "teach";
  scene.nodes = {0, body_index};
  scene.extras = extras;

  // Marker nodes: one per action, on the ground under the pelvis at its first frame.
  const auto& actions = extras.Get("actions");
  int64_t start = 0;
  for (size_t i = 0; i < m.texts.size(); ++i) {
    const Vec3 p = rig::yup_root_position(m, std::min<int64_t>(start, m.frames - 1));
    tinygltf::Node n;
    n.name = "action " + std::to_string(i + 1) + ": " + m.texts[i];
    n.translation = {p.x, 0.0, p.z};
    n.extras = actions.Get(int(i));
    model.nodes.push_back(n);
    scene.nodes.push_back(int(model.nodes.size()) - 1);
    start += m.lengths[i];
  }
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  pack.finish();
  return model;
}

}  // namespace

std::string glb_bytes_tinygltf(const body::MotionResult& m) {  // exported below
  const tinygltf::Model model = build_model(m);
  std::ostringstream out;
  tinygltf::TinyGLTF gltf;
  if (!gltf.WriteGltfSceneToStream(&model, out, false, true) || !out)
    throw Error("glb: tinygltf could not serialize the model");
  return out.str();
}

}  // namespace teach::io

extern "C" __attribute__((visibility("default"))) const teach::io::GltfBackend* teach_gltf_backend_v1() {
  static constexpr teach::io::GltfBackend backend = {&teach::io::glb_bytes_tinygltf};
  return &backend;
}
