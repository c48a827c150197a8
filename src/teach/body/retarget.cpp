#include "teach/body/retarget.h"

#include <torch/torch.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "teach/body/fk.h"
#include "teach/core/error.h"
#include "teach/data/amass.h"

namespace teach::body {
namespace {

constexpr double kSmplLegLength = 0.77;  // about |hip->knee| + |knee->ankle| of the SMPL rest body

// Joints a map must give: without them the body's pose is undetermined.
constexpr std::array<int, 18> kRequired = {kPelvis,    kLeftHip,       kRightHip,      kLeftKnee,  kRightKnee,
                                           kLeftAnkle, kRightAnkle,    kSpine3,        kLeftFoot,  kRightFoot,
                                           kNeck,      kHead,          kLeftShoulder,  kRightShoulder,
                                           kLeftElbow, kRightElbow,    kLeftWrist,     kRightWrist};

std::vector<int> children_of(int j) {
  std::vector<int> c;
  for (int i = 0; i < kNumJoints; ++i)
    if (kParents[i] == j) c.push_back(i);
  return c;
}

double rest_length(int j) {
  const auto& o = kRestOffsets[j];
  return std::sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
}

// Orthonormal frames [x, y, z] as columns from an across (x) and an up (y) direction.
at::Tensor frame_from(const at::Tensor& across, const at::Tensor& up) {
  auto x = across / across.norm(2, -1, true).clamp_min(1e-9);
  auto y = up - (up * x).sum(-1, true) * x;
  y = y / y.norm(2, -1, true).clamp_min(1e-9);
  auto z = torch::cross(x, y, -1);
  return torch::stack({x, y, z}, -1);
}

// The minimal rotation taking unit a to unit b, batched (..., 3) -> (..., 3, 3).
at::Tensor swing(const at::Tensor& a_in, const at::Tensor& b_in) {
  auto a = a_in / a_in.norm(2, -1, true).clamp_min(1e-12);
  auto b = b_in / b_in.norm(2, -1, true).clamp_min(1e-12);
  auto v = torch::cross(a, b, -1);
  auto c = (a * b).sum(-1, true).unsqueeze(-1);  // (..., 1, 1)
  auto vx = v.select(-1, 0), vy = v.select(-1, 1), vz = v.select(-1, 2);
  auto o = torch::zeros_like(vx);
  auto K = torch::stack({o, -vz, vy, vz, o, -vx, -vy, vx, o}, -1).unflatten(-1, {3, 3});
  auto eye = torch::eye(3, a.options()).expand_as(K);
  // Near-opposite directions: turn half-way round an axis perpendicular to a.
  auto opposite = c < -1 + 1e-9;
  auto safe_c = torch::where(opposite, torch::zeros_like(c), c);
  auto R = eye + K + torch::matmul(K, K) / (1 + safe_c);
  auto perp = torch::cross(a, torch::tensor({1.0, 0.0, 0.0}, a.options()).expand_as(a), -1);
  auto perp2 = torch::cross(a, torch::tensor({0.0, 1.0, 0.0}, a.options()).expand_as(a), -1);
  perp = torch::where(perp.norm(2, -1, true) < 1e-6, perp2, perp);
  perp = perp / perp.norm(2, -1, true);
  auto flip = 2 * torch::matmul(perp.unsqueeze(-1), perp.unsqueeze(-2)) - eye;
  return torch::where(opposite, flip, R);
}

// The rotation Q minimizing sum |Q u_i - d_i|^2 (Wahba), u and d (..., n, 3) unit rows.
at::Tensor wahba(const at::Tensor& u, const at::Tensor& d) {
  auto B = torch::matmul(d.transpose(-1, -2), u);  // sum d u^T
  auto [U, S, Vh] = torch::linalg_svd(B, false);
  auto det = torch::linalg_det(torch::matmul(U, Vh));
  auto D = torch::ones_like(S);
  D.select(-1, 2).copy_(det);
  return torch::matmul(U * D.unsqueeze(-2), Vh);
}

char parse_axis(const nlohmann::json& v, const std::string& name) {
  if (!v.is_string()) throw Error("rig map " + name + ": up_axis must be \"Y\", \"Z\" or \"detect\"");
  const auto s = v.get<std::string>();
  if (s == "Y" || s == "y") return 'Y';
  if (s == "Z" || s == "z") return 'Z';
  if (s == "detect") return 0;
  throw Error("rig map " + name + ": up_axis must be \"Y\", \"Z\" or \"detect\", got \"" + s + "\"");
}

RigPoint parse_point(const nlohmann::json& v, const std::string& where) {
  if (!v.is_string() || v.get<std::string>().empty()) throw Error(where + ": expected a joint name");
  std::string s = v.get<std::string>();
  const std::string prefix = "End Site of ";
  if (s.rfind(prefix, 0) == 0) return {s.substr(prefix.size()), true};
  return {s, false};
}

// Mapped source points of every frame, metres, Z up: (F, 22, 3); unmapped joints are NaN.
at::Tensor source_points(const data::Bvh& bvh, const RigMap& map, char up, double unit) {
  std::array<std::vector<std::pair<int, bool>>, kNumJoints> idx;
  for (int j = 0; j < kNumJoints; ++j)
    for (const auto& p : map.points[j]) {
      const int b = bvh.find_joint(p.joint);
      if (b < 0) throw Error("rig map '" + map.rig + "': joint '" + p.joint + "' (for " + std::string(kJointNames[j]) + ") is not in the BVH");
      if (p.end_site && !bvh.joints[b].end_site)
        throw Error("rig map '" + map.rig + "': joint '" + p.joint + "' has no End Site");
      idx[j].push_back({b, p.end_site});
    }
  const auto poses = data::bvh_global_positions(bvh);
  const int64_t F = static_cast<int64_t>(poses.size());
  auto out = torch::full({F, kNumJoints, 3}, std::nan(""), torch::kFloat64);
  auto a = out.accessor<double, 3>();
  for (int64_t f = 0; f < F; ++f)
    for (int j = 0; j < kNumJoints; ++j) {
      if (idx[j].empty()) continue;
      Vec3 s{};
      for (auto [b, end] : idx[j]) s = s + (end ? poses[f].end_sites[b] : poses[f].positions[b]);
      s = (unit / double(idx[j].size())) * s;
      if (up == 'Y') s = Vec3{s.x, -s.z, s.y};  // Y up -> Z up: a +90 degree turn about X
      a[f][j][0] = s.x, a[f][j][1] = s.y, a[f][j][2] = s.z;
    }
  return out;
}

// Replaces short spikes (a main joint faster than `speed` that comes back within `max_len`
// frames) by linear interpolation between the good frames around them. Returns the count.
int repair_glitches(at::Tensor& P, double fps, const RetargetOptions& opt) {
  const int64_t F = P.size(0);
  auto mapped = ~torch::isnan(P.select(2, 0)[0]);
  auto Pm = P.index({torch::indexing::Slice(), mapped});  // (F, M, 3)
  auto a = Pm.accessor<double, 3>();
  const int64_t M = Pm.size(1);
  const double max_step = opt.glitch_speed / fps;
  auto too_far = [&](int64_t f0, int64_t f1) {
    const double lim = max_step * double(f1 - f0);
    for (int64_t m = 0; m < M; ++m) {
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += (a[f1][m][k] - a[f0][m][k]) * (a[f1][m][k] - a[f0][m][k]);
      if (d2 > lim * lim) return true;
    }
    return false;
  };
  int repaired = 0;
  for (int64_t f = 1; f < F; ++f) {
    if (!too_far(f - 1, f)) continue;
    for (int64_t g = f + 1; g < std::min(F, f + opt.max_glitch_frames + 1); ++g) {
      if (too_far(f - 1, g)) continue;
      for (int64_t h = f; h < g; ++h) {
        const double w = double(h - f + 1) / double(g - f + 1);
        for (int64_t m = 0; m < M; ++m)
          for (int k = 0; k < 3; ++k) a[h][m][k] = (1 - w) * a[f - 1][m][k] + w * a[g][m][k];
      }
      repaired += static_cast<int>(g - f);
      f = g;
      break;
    }
  }
  P.index_put_({torch::indexing::Slice(), mapped}, Pm);
  return repaired;
}

// 30 fps: the AMASS rule (pick frames on an even linspace) when downsampling, linear
// interpolation when the source is slower than the target.
at::Tensor resample(const at::Tensor& P, double fps, double target) {
  const int64_t F = P.size(0);
  if (fps >= target) {
    auto idx = data::resample_indices(F, fps, target);
    return P.index_select(0, torch::tensor(idx, torch::kInt64));
  }
  if (double(F) < data::kMinClipSeconds * fps)
    throw Error("clip too short: " + std::to_string(F) + " frames at " + std::to_string(fps) + " fps is under 0.5 s");
  const int64_t T = static_cast<int64_t>(std::floor(double(F - 1) / fps * target)) + 1;
  auto t = torch::arange(T, torch::kFloat64) * (fps / target);
  auto i0 = t.floor().clamp_max(double(F - 1)).to(torch::kInt64);
  auto i1 = (i0 + 1).clamp_max(F - 1);
  auto w = (t - i0.to(torch::kFloat64)).view({T, 1, 1});
  return P.index_select(0, i0) * (1 - w) + P.index_select(0, i1) * w;
}

// Places the joints a rig lacks on the segments between mapped neighbours.
void synthesize_missing(at::Tensor& P, const std::array<bool, kNumJoints>& have) {
  auto lerp = [&](int a, int b, double w) { return P.select(1, a) * (1 - w) + P.select(1, b) * w; };
  const double l1 = rest_length(kSpine1), l2 = rest_length(kSpine2), l3 = rest_length(kSpine3);
  if (!have[kSpine1] && !have[kSpine2]) {
    P.select(1, kSpine1).copy_(lerp(kPelvis, kSpine3, l1 / (l1 + l2 + l3)));
    P.select(1, kSpine2).copy_(lerp(kPelvis, kSpine3, (l1 + l2) / (l1 + l2 + l3)));
  } else if (!have[kSpine1]) {
    P.select(1, kSpine1).copy_(lerp(kPelvis, kSpine2, l1 / (l1 + l2)));
  } else if (!have[kSpine2]) {
    P.select(1, kSpine2).copy_(lerp(kSpine1, kSpine3, l2 / (l2 + l3)));
  }
  for (auto [collar, shoulder] : {std::pair{kLeftCollar, kLeftShoulder}, std::pair{kRightCollar, kRightShoulder}})
    if (!have[collar]) {
      const double lc = rest_length(collar), ls = rest_length(shoulder);
      P.select(1, collar).copy_(lerp(kSpine3, shoulder, lc / (lc + ls)));
    }
}

double leg_length(const at::Tensor& P) {
  auto len = [&](int a, int b) { return (P.select(1, a) - P.select(1, b)).norm(2, -1).mean().item<double>(); };
  return 0.5 * (len(kLeftHip, kLeftKnee) + len(kLeftKnee, kLeftAnkle) + len(kRightHip, kRightKnee) +
                len(kRightKnee, kRightAnkle));
}

at::Tensor lowest_foot(const at::Tensor& J) {
  auto feet = torch::stack({J.select(1, kLeftAnkle), J.select(1, kRightAnkle), J.select(1, kLeftFoot),
                            J.select(1, kRightFoot)}, 1);
  return std::get<0>(feet.select(2, 2).min(1));
}

}  // namespace

RigMap parse_rig_map(const std::string& json_text, const std::string& name) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::parse_error& e) {
    throw Error("rig map " + name + ": invalid JSON (" + std::string(e.what()) + ")");
  }
  if (!j.is_object()) throw Error("rig map " + name + ": expected a JSON object");
  RigMap m;
  m.rig = j.value("rig", name);
  m.description = j.value("description", "");
  if (j.contains("up_axis")) m.up_axis = parse_axis(j["up_axis"], name);
  if (j.contains("unit_scale")) {
    const auto& u = j["unit_scale"];
    if (u.is_string() && u.get<std::string>() == "detect") m.unit_scale = 0;
    else if (u.is_number() && std::isfinite(u.get<double>()) && u.get<double>() > 0) m.unit_scale = u.get<double>();
    else throw Error("rig map " + name + ": unit_scale must be a positive number or \"detect\"");
  }
  if (!j.contains("joints") || !j["joints"].is_object()) throw Error("rig map " + name + ": missing the \"joints\" object");
  for (const auto& [key, v] : j["joints"].items()) {
    const int idx = joint_index(key);
    if (idx < 0) throw Error("rig map " + name + ": '" + key + "' is not an SMPL body joint");
    const std::string where = "rig map " + name + ": joints." + key;
    if (v.is_null()) continue;
    if (v.is_array()) {
      for (const auto& e : v) m.points[idx].push_back(parse_point(e, where));
    } else {
      m.points[idx].push_back(parse_point(v, where));
    }
  }
  for (int r : kRequired)
    if (m.points[r].empty())
      throw Error("rig map " + name + ": " + std::string(kJointNames[r]) + " must be mapped");
  return m;
}

RigMap load_rig_map(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error("rig map: cannot open " + path.string());
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_rig_map(ss.str(), path.string());
}

char detect_up_axis(const data::Bvh& bvh, const RigMap& map) {
  auto P = source_points(bvh, map, 'Z', 1.0);  // file axes (Z-up means: no conversion)
  auto v = (P[0][kHead] - 0.5 * (P[0][kLeftAnkle] + P[0][kRightAnkle]));
  const int axis = v.abs().argmax().item<int>();
  if (axis == 0 || v[axis].item<double>() <= 0)
    throw Error("rig '" + map.rig + "': cannot detect the up axis (the head is not above the ankles along +Y or +Z)");
  return axis == 1 ? 'Y' : 'Z';
}

double detect_unit_scale(const data::Bvh& bvh, const RigMap& map) {
  auto P = source_points(bvh, map, 'Z', 1.0);
  const double leg = leg_length(P);
  if (!(leg > 0)) throw Error("rig '" + map.rig + "': zero leg length, cannot detect the unit");
  const double want = kSmplLegLength / leg;
  double best = 0, best_d = 1e9;
  for (double u : {1.0, 0.01, 0.001, 0.0254, 0.056444}) {
    const double d = std::abs(std::log(want / u));
    if (d < best_d) best = u, best_d = d;
  }
  if (best_d > std::log(2.0))
    throw Error("rig '" + map.rig + "': the leg is " + std::to_string(leg) + " file units long: no known unit fits; declare unit_scale");
  return best;
}

RetargetResult retarget_bvh(const data::Bvh& bvh, const RigMap& map, const RetargetOptions& opt) {
  if (bvh.frames < 1) throw Error("retarget: the BVH has no frames");
  RetargetQuality q;
  q.up_axis = map.up_axis ? map.up_axis : detect_up_axis(bvh, map);
  q.unit_scale = map.unit_scale > 0 ? map.unit_scale : detect_unit_scale(bvh, map);
  // Frame Time is often written rounded (0.033333333 for 30 fps): a rate this close to a whole
  // number is that number, or downsampling would drop a frame (int(30 / 30.0000003 * n) = n - 1).
  double fps = 1.0 / bvh.frame_time;
  if (std::abs(fps - std::round(fps)) < 1e-4 * fps) fps = std::round(fps);

  std::array<bool, kNumJoints> have{};
  for (int j = 0; j < kNumJoints; ++j) have[j] = !map.points[j].empty();

  auto raw = source_points(bvh, map, q.up_axis, q.unit_scale);
  auto P = raw.clone();
  q.glitch_frames_repaired = repair_glitches(P, fps, opt);
  // Legs as long as the SMPL rest skeleton's, measured on the source frames: frames that
  // upsampling interpolates have shorter chords, which would bias the scale upwards.
  q.scale = (0.5 * (rest_length(kLeftKnee) + rest_length(kLeftAnkle) + rest_length(kRightKnee) +
                    rest_length(kRightAnkle))) / leg_length(P);
  P = resample(P, fps, opt.target_fps);
  raw = resample(raw, fps, opt.target_fps);
  P = P * q.scale;
  raw = raw * q.scale;
  synthesize_missing(P, have);
  if (torch::isnan(P).any().item<bool>()) throw Error("retarget: rig '" + map.rig + "' gives non-finite joint positions");

  const int64_t T = P.size(0);
  auto G = std::vector<at::Tensor>(kNumJoints);
  auto R = std::vector<at::Tensor>(kNumJoints);
  auto off = rest_offsets(torch::kFloat64);
  // Pelvis: the frame of the hip line and the spine, against the same frame of the rest body.
  auto Ft = frame_from(P.select(1, kLeftHip) - P.select(1, kRightHip), P.select(1, kSpine3) - P.select(1, kPelvis));
  auto Fr = frame_from(off[kLeftHip] - off[kRightHip], off[kSpine1] + off[kSpine2] + off[kSpine3]);
  G[0] = torch::matmul(Ft, Fr.transpose(0, 1));
  R[0] = G[0];
  for (int j = 1; j < kNumJoints; ++j) {
    const auto& Gp = G[kParents[j]];
    const auto ch = children_of(j);
    if (ch.empty()) {
      G[j] = Gp;
    } else if (ch.size() == 1) {
      auto u = torch::matmul(Gp, off[ch[0]].unsqueeze(-1)).squeeze(-1);
      G[j] = torch::matmul(swing(u, P.select(1, ch[0]) - P.select(1, j)), Gp);
    } else {
      std::vector<at::Tensor> us, ds;
      for (int c : ch) {
        auto u = torch::matmul(Gp, off[c].unsqueeze(-1)).squeeze(-1);
        auto d = P.select(1, c) - P.select(1, j);
        us.push_back(u / u.norm(2, -1, true));
        ds.push_back(d / d.norm(2, -1, true).clamp_min(1e-9));
      }
      G[j] = torch::matmul(wahba(torch::stack(us, 1), torch::stack(ds, 1)), Gp);
    }
    R[j] = torch::matmul(Gp.transpose(-1, -2), G[j]);
  }
  RetargetResult res;
  res.fps = opt.target_fps;
  res.rots = torch::stack(R, 1);
  // Rigs place their pelvis joint differently (CMU 10 cm above the hips, Daz below them), so
  // the body is placed by the hip centre, where the equally long legs start.
  auto hip_centre = [](const at::Tensor& J) { return 0.5 * (J.select(1, kLeftHip) + J.select(1, kRightHip)); };
  auto at_origin = forward_kinematics(res.rots, torch::zeros({T, 3}, torch::kFloat64));
  res.trans = hip_centre(P) - hip_centre(at_origin);
  // Then the feet at the source's height: SMPL's ankles and toes sit differently from a rig's.
  // Matched on the 5th percentile of the lowest foot over time, which short glitches (feet
  // shooting below the floor for a frame) do not move.
  auto low = [](const at::Tensor& h) { return torch::quantile(h, 0.05).item<double>(); };
  const double delta = low(lowest_foot(P)) - low(lowest_foot(at_origin + res.trans.unsqueeze(1)));
  res.trans.select(1, 2).add_(delta);
  res.joints = at_origin + res.trans.unsqueeze(1);
  q.floor_shift_m = delta;

  // Quality against the scaled source.
  double art_sum = 0, torso_sum = 0;
  int64_t art_n = 0, torso_n = 0;
  for (int c = 1; c < kNumJoints; ++c) {
    const int j = kParents[c];
    if (!have[c] || !have[j]) continue;
    auto ds = P.select(1, c) - P.select(1, j);
    auto dr = res.joints.select(1, c) - res.joints.select(1, j);
    auto cosang = ((ds * dr).sum(-1) / (ds.norm(2, -1) * dr.norm(2, -1)).clamp_min(1e-12)).clamp(-1, 1);
    auto deg = torch::acos(cosang) * (180.0 / M_PI);
    BoneError b{std::string(kJointNames[j]) + "->" + std::string(kJointNames[c]), children_of(j).size() == 1,
                deg.mean().item<double>(), deg.max().item<double>()};
    if (b.articulated) {
      art_sum += deg.sum().item<double>(), art_n += T;
      q.bone_max_deg = std::max(q.bone_max_deg, b.max_deg);
    } else {
      torso_sum += deg.sum().item<double>(), torso_n += T;
    }
    q.bones.push_back(b);
  }
  q.bone_mean_deg = art_n ? art_sum / double(art_n) : 0;
  q.torso_mean_deg = torso_n ? torso_sum / double(torso_n) : 0;
  // The root trajectory at the hip centre, against the source before glitch repair; it
  // includes the feet-height shift.
  q.root_error_m = (hip_centre(res.joints) - hip_centre(raw)).norm(2, -1).mean().item<double>();
  q.foot_height_error_m = (lowest_foot(res.joints) - lowest_foot(P)).abs().mean().item<double>();
  std::vector<int64_t> mapped;
  for (int j = 0; j < kNumJoints; ++j)
    if (have[j]) mapped.push_back(j);
  auto mi = torch::tensor(mapped, torch::kInt64);
  q.joint_error_m = (res.joints.index_select(1, mi) - P.index_select(1, mi)).norm(2, -1).mean().item<double>();
  res.quality = std::move(q);
  return res;
}

}  // namespace teach::body
