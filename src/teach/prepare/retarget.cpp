#include "teach/prepare/retarget.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <span>
#include <sstream>

#include "teach/body/fk.h"
#include "teach/core/error.h"
#include "teach/core/input_file.h"
#include "teach/data/amass.h"
#include "teach/geometry/rotation.h"

namespace teach::prepare {

using namespace teach::body;  // retargeting is skeleton work through and through

namespace {

constexpr double kSmplLegLength = 0.77;  // about |hip->knee| + |knee->ankle| of the SMPL rest body

// Joints a map must give: without them the body's pose is undetermined.
constexpr std::array<int, 18> kRequired = {
    kPelvis,    kLeftHip, kRightHip, kLeftKnee,     kRightKnee,     kLeftAnkle, kRightAnkle, kSpine3,    kLeftFoot,
    kRightFoot, kNeck,    kHead,     kLeftShoulder, kRightShoulder, kLeftElbow, kRightElbow, kLeftWrist, kRightWrist};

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

// Orthonormal frame [x, y, z] as columns from an across (x) and an up (y) direction.
Mat3 frame_from(const Vec3& across, const Vec3& up) { return geometry::orthonormal_rows(across, up, 1e-9).transpose(); }

// The minimal rotation taking direction a to direction b.
Mat3 swing(const Vec3& a_in, const Vec3& b_in) {
  const Vec3 a = (1.0 / std::max(norm(a_in), 1e-12)) * a_in;
  const Vec3 b = (1.0 / std::max(norm(b_in), 1e-12)) * b_in;
  const double c = dot(a, b);
  Mat3 R;
  if (c < -1 + 1e-9) {
    // Near-opposite directions: turn half-way round an axis perpendicular to a.
    Vec3 perp = cross(a, Vec3{1, 0, 0});
    if (norm(perp) < 1e-6) perp = cross(a, Vec3{0, 1, 0});
    perp = (1.0 / norm(perp)) * perp;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) R(r, k) = 2 * perp[r] * perp[k] - (r == k ? 1.0 : 0.0);
    return R;
  }
  const Mat3 K = skew(cross(a, b)), K2 = K * K;
  for (int i = 0; i < 9; ++i) R.m[i] = (i % 4 == 0 ? 1.0 : 0.0) + K.m[i] + K2.m[i] / (1 + c);
  return R;
}

// The rotation Q maximizing sum d_i . (Q u_i) (Wahba's problem), by Horn's quaternion method:
// the eigenvector of the largest eigenvalue of a symmetric 4x4 matrix, found by Jacobi sweeps.
Mat3 wahba(std::span<const Vec3> u, std::span<const Vec3> d) {
  double S[3][3] = {};
  for (size_t i = 0; i < u.size(); ++i)
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) S[r][k] += u[i][r] * d[i][k];
  const double xx = S[0][0], xy = S[0][1], xz = S[0][2], yx = S[1][0], yy = S[1][1], yz = S[1][2], zx = S[2][0],
               zy = S[2][1], zz = S[2][2];
  double N[4][4] = {{xx + yy + zz, yz - zy, zx - xz, xy - yx},
                    {yz - zy, xx - yy - zz, xy + yx, zx + xz},
                    {zx - xz, xy + yx, -xx + yy - zz, yz + zy},
                    {xy - yx, zx + xz, yz + zy, -xx - yy + zz}};
  double V[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  for (int sweep = 0; sweep < 50; ++sweep) {
    double off = 0;
    for (int p = 0; p < 4; ++p)
      for (int q = p + 1; q < 4; ++q) off += N[p][q] * N[p][q];
    if (off < 1e-30) break;
    for (int p = 0; p < 4; ++p)
      for (int q = p + 1; q < 4; ++q) {
        if (std::abs(N[p][q]) < 1e-300) continue;
        const double theta = (N[q][q] - N[p][p]) / (2 * N[p][q]);
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 4; ++k) {  // N <- J^T N J, columns then rows
          const double nkp = N[k][p], nkq = N[k][q];
          N[k][p] = c * nkp - s * nkq, N[k][q] = s * nkp + c * nkq;
        }
        for (int k = 0; k < 4; ++k) {
          const double npk = N[p][k], nqk = N[q][k];
          N[p][k] = c * npk - s * nqk, N[q][k] = s * npk + c * nqk;
        }
        for (int k = 0; k < 4; ++k) {
          const double vkp = V[k][p], vkq = V[k][q];
          V[k][p] = c * vkp - s * vkq, V[k][q] = s * vkp + c * vkq;
        }
      }
  }
  int best = 0;
  for (int k = 1; k < 4; ++k)
    if (N[k][k] > N[best][best]) best = k;
  return geometry::quaternion_to_matrix({V[0][best], V[1][best], V[2][best], V[3][best]});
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

// Mapped source points of every frame, metres, Z up: frames x 22; unmapped joints are NaN.
using Points = std::vector<Vec3>;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Points source_points(const formats::Bvh& bvh, const RigMap& map, char up, double unit) {
  std::array<std::vector<std::pair<int, bool>>, kNumJoints> idx;
  for (int j = 0; j < kNumJoints; ++j)
    for (const auto& p : map.points[j]) {
      const int b = bvh.find_joint(p.joint);
      if (b < 0)
        throw Error("rig map '" + map.rig + "': joint '" + p.joint + "' (for " + std::string(kJointNames[j]) +
                    ") is not in the BVH");
      if (p.end_site && !bvh.joints[b].end_site)
        throw Error("rig map '" + map.rig + "': joint '" + p.joint + "' has no End Site");
      idx[j].push_back({b, p.end_site});
    }
  const auto poses = formats::bvh_global_positions(bvh, map.position_channels);
  const size_t F = poses.size();
  Points out(F * kNumJoints, Vec3{kNaN, kNaN, kNaN});
  for (size_t f = 0; f < F; ++f)
    for (int j = 0; j < kNumJoints; ++j) {
      if (idx[j].empty()) continue;
      Vec3 s{};
      for (auto [b, end] : idx[j]) s = s + (end ? poses[f].end_sites[b] : poses[f].positions[b]);
      s = (unit / double(idx[j].size())) * s;
      if (up == 'Y') s = Vec3{s.x, -s.z, s.y};  // Y up -> Z up: a +90 degree turn about X
      out[f * kNumJoints + j] = s;
    }
  return out;
}

int64_t frames_of(const Points& P) { return int64_t(P.size() / kNumJoints); }
Vec3& at(Points& P, int64_t f, int j) { return P[size_t(f * kNumJoints + j)]; }
const Vec3& at(const Points& P, int64_t f, int j) { return P[size_t(f * kNumJoints + j)]; }

// Replaces short spikes (a main joint faster than `speed` that comes back within `max_len`
// frames) by linear interpolation between the good frames around them. Returns the count.
int repair_glitches(Points& P, double fps, const RetargetOptions& opt) {
  const int64_t F = frames_of(P);
  std::vector<int> mapped;
  for (int j = 0; j < kNumJoints; ++j)
    if (!std::isnan(at(P, 0, j).x)) mapped.push_back(j);
  const double max_step = opt.glitch_speed / fps;
  auto too_far = [&](int64_t f0, int64_t f1) {
    const double lim = max_step * double(f1 - f0);
    for (int j : mapped) {
      const Vec3 d = at(P, f1, j) - at(P, f0, j);
      if (dot(d, d) > lim * lim) return true;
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
        for (int j : mapped) at(P, h, j) = (1 - w) * at(P, f - 1, j) + w * at(P, g, j);
      }
      repaired += static_cast<int>(g - f);
      f = g;
      break;
    }
  }
  return repaired;
}

// 30 fps: the AMASS rule (pick frames on an even linspace) when downsampling, linear
// interpolation when the source is slower than the target.
Points resample(const Points& P, double fps, double target) {
  const int64_t F = frames_of(P);
  Points out;
  if (fps >= target) {
    for (int64_t f : data::resample_indices(F, fps, target))
      out.insert(out.end(), P.begin() + f * kNumJoints, P.begin() + (f + 1) * kNumJoints);
    return out;
  }
  if (double(F) < data::kMinClipSeconds * fps)
    throw Error("clip too short: " + std::to_string(F) + " frames at " + std::to_string(fps) + " fps is under 0.5 s");
  const int64_t T = static_cast<int64_t>(std::floor(double(F - 1) / fps * target)) + 1;
  out.resize(size_t(T * kNumJoints));
  for (int64_t k = 0; k < T; ++k) {
    const double t = double(k) * (fps / target);
    const int64_t i0 = std::min<int64_t>(int64_t(std::floor(t)), F - 1), i1 = std::min<int64_t>(i0 + 1, F - 1);
    const double w = t - double(i0);
    for (int j = 0; j < kNumJoints; ++j) at(out, k, j) = (1 - w) * at(P, i0, j) + w * at(P, i1, j);
  }
  return out;
}

// Places the joints a rig lacks on the segments between mapped neighbours.
void synthesize_missing(Points& P, const std::array<bool, kNumJoints>& have) {
  const int64_t F = frames_of(P);
  auto lerp = [&](int dst, int a, int b, double w) {
    for (int64_t f = 0; f < F; ++f) at(P, f, dst) = (1 - w) * at(P, f, a) + w * at(P, f, b);
  };
  const double l1 = rest_length(kSpine1), l2 = rest_length(kSpine2), l3 = rest_length(kSpine3);
  if (!have[kSpine1] && !have[kSpine2]) {
    lerp(kSpine1, kPelvis, kSpine3, l1 / (l1 + l2 + l3));
    lerp(kSpine2, kPelvis, kSpine3, (l1 + l2) / (l1 + l2 + l3));
  } else if (!have[kSpine1]) {
    lerp(kSpine1, kPelvis, kSpine2, l1 / (l1 + l2));
  } else if (!have[kSpine2]) {
    lerp(kSpine2, kSpine1, kSpine3, l2 / (l2 + l3));
  }
  for (auto [collar, shoulder] : {std::pair{kLeftCollar, kLeftShoulder}, std::pair{kRightCollar, kRightShoulder}})
    if (!have[collar]) {
      const double lc = rest_length(collar), ls = rest_length(shoulder);
      lerp(collar, kSpine3, shoulder, lc / (lc + ls));
    }
}

// Mean over frames of |P[a] - P[b]|.
double mean_distance(const Points& P, int a, int b) {
  const int64_t F = frames_of(P);
  double s = 0;
  for (int64_t f = 0; f < F; ++f) s += norm(at(P, f, a) - at(P, f, b));
  return s / double(F);
}

double leg_length(const Points& P) {
  return 0.5 * (mean_distance(P, kLeftHip, kLeftKnee) + mean_distance(P, kLeftKnee, kLeftAnkle) +
                mean_distance(P, kRightHip, kRightKnee) + mean_distance(P, kRightKnee, kRightAnkle));
}

double lowest_foot(const Points& J, int64_t f) {
  return std::min({at(J, f, kLeftAnkle).z, at(J, f, kRightAnkle).z, at(J, f, kLeftFoot).z, at(J, f, kRightFoot).z});
}

// The q-quantile with linear interpolation between the order statistics (torch.quantile).
double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * double(v.size() - 1);
  const size_t lo = size_t(std::floor(pos)), hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - double(lo)) * (v[hi] - v[lo]);
}

Vec3 hip_centre(const Points& J, int64_t f) { return 0.5 * (at(J, f, kLeftHip) + at(J, f, kRightHip)); }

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
    if (u.is_string() && u.get<std::string>() == "detect")
      m.unit_scale = 0;
    else if (u.is_number() && std::isfinite(u.get<double>()) && u.get<double>() > 0)
      m.unit_scale = u.get<double>();
    else
      throw Error("rig map " + name + ": unit_scale must be a positive number or \"detect\"");
  }
  if (j.contains("position_channels")) {
    const auto& v = j["position_channels"];
    const std::string s = v.is_string() ? v.get<std::string>() : "";
    if (s == "add")
      m.position_channels = formats::BvhPositionChannels::add_to_offset;
    else if (s == "replace")
      m.position_channels = formats::BvhPositionChannels::replace_offset;
    else
      throw Error("rig map " + name + ": position_channels must be \"add\" or \"replace\"");
  }
  if (!j.contains("joints") || !j["joints"].is_object())
    throw Error("rig map " + name + ": missing the \"joints\" object");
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
    if (m.points[r].empty()) throw Error("rig map " + name + ": " + std::string(kJointNames[r]) + " must be mapped");
  return m;
}

RigMap load_rig_map(const std::filesystem::path& path) {
  return parse_rig_map(read_input(path, InputKind::rig_map), path.string());
}

char detect_up_axis(const formats::Bvh& bvh, const RigMap& map) {
  const auto P = source_points(bvh, map, 'Z', 1.0);  // file axes (Z-up means: no conversion)
  const Vec3 v = at(P, 0, kHead) - 0.5 * (at(P, 0, kLeftAnkle) + at(P, 0, kRightAnkle));
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(v[k]) > std::abs(v[axis])) axis = k;
  if (axis == 0 || v[axis] <= 0)
    throw Error("rig '" + map.rig + "': cannot detect the up axis (the head is not above the ankles along +Y or +Z)");
  return axis == 1 ? 'Y' : 'Z';
}

double detect_unit_scale(const formats::Bvh& bvh, const RigMap& map) {
  const double leg = leg_length(source_points(bvh, map, 'Z', 1.0));
  if (!(leg > 0)) throw Error("rig '" + map.rig + "': zero leg length, cannot detect the unit");
  const double want = kSmplLegLength / leg;
  double best = 0, best_d = 1e9;
  for (double u : {1.0, 0.01, 0.001, 0.0254, 0.056444}) {
    const double d = std::abs(std::log(want / u));
    if (d < best_d) best = u, best_d = d;
  }
  if (best_d > std::log(2.0))
    throw Error("rig '" + map.rig + "': the leg is " + std::to_string(leg) +
                " file units long: no known unit fits; declare unit_scale");
  return best;
}

RetargetResult retarget_bvh(const formats::Bvh& bvh, const RigMap& map, const RetargetOptions& opt) {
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
  auto P = raw;
  q.glitch_frames_repaired = repair_glitches(P, fps, opt);
  // Legs as long as the SMPL rest skeleton's, measured on the source frames: frames that
  // upsampling interpolates have shorter chords, which would bias the scale upwards.
  q.scale =
      (0.5 * (rest_length(kLeftKnee) + rest_length(kLeftAnkle) + rest_length(kRightKnee) + rest_length(kRightAnkle))) /
      leg_length(P);
  P = resample(P, fps, opt.target_fps);
  raw = resample(raw, fps, opt.target_fps);
  for (auto& p : P) p = q.scale * p;
  for (auto& p : raw) p = q.scale * p;
  synthesize_missing(P, have);
  for (const auto& p : P)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw Error("retarget: rig '" + map.rig + "' gives non-finite joint positions");

  const int64_t T = frames_of(P);
  const auto& off = rest_offsets();
  RetargetResult res;
  res.fps = opt.target_fps;
  res.motion.rots.resize(size_t(T * kNumJoints));
  res.motion.trans.resize(static_cast<size_t>(T));
  // Pelvis: the frame of the hip line and the spine, against the same frame of the rest body.
  const Mat3 Fr_t = frame_from(off[kLeftHip] - off[kRightHip], off[kSpine1] + off[kSpine2] + off[kSpine3]).transpose();
  std::vector<std::vector<int>> children(kNumJoints);
  for (int j = 0; j < kNumJoints; ++j) children[j] = children_of(j);
  std::array<Mat3, kNumJoints> G;
  std::vector<Vec3> us, ds;
  for (int64_t f = 0; f < T; ++f) {
    Mat3* R = &res.motion.rots[size_t(f * kNumJoints)];
    G[0] = frame_from(at(P, f, kLeftHip) - at(P, f, kRightHip), at(P, f, kSpine3) - at(P, f, kPelvis)) * Fr_t;
    R[0] = G[0];
    for (int j = 1; j < kNumJoints; ++j) {
      const Mat3& Gp = G[kParents[j]];
      const auto& ch = children[j];
      if (ch.empty()) {
        G[j] = Gp;
      } else if (ch.size() == 1) {
        G[j] = swing(Gp * off[ch[0]], at(P, f, ch[0]) - at(P, f, j)) * Gp;
      } else {
        us.clear(), ds.clear();
        for (int c : ch) {
          const Vec3 u = Gp * off[c], d = at(P, f, c) - at(P, f, j);
          us.push_back((1.0 / norm(u)) * u);
          ds.push_back((1.0 / std::max(norm(d), 1e-9)) * d);
        }
        G[j] = wahba(us, ds) * Gp;
      }
      R[j] = Gp.transpose() * G[j];
    }
  }
  // Rigs place their pelvis joint differently (CMU 10 cm above the hips, Daz below them), so
  // the body is placed by the hip centre, where the equally long legs start.
  const std::vector<Vec3> zeros(static_cast<size_t>(T));
  auto J = forward_kinematics(res.motion.rots, zeros);  // at the origin
  for (int64_t f = 0; f < T; ++f) res.motion.trans[f] = hip_centre(P, f) - hip_centre(J, f);
  // Then the feet at the source's height: SMPL's ankles and toes sit differently from a rig's.
  // Matched on the 5th percentile of the lowest foot over time, which short glitches (feet
  // shooting below the floor for a frame) do not move.
  std::vector<double> low_src(static_cast<size_t>(T)), low_ours(static_cast<size_t>(T));
  for (int64_t f = 0; f < T; ++f) {
    low_src[f] = lowest_foot(P, f);
    low_ours[f] = lowest_foot(J, f) + res.motion.trans[f].z;
  }
  const double delta = quantile(low_src, 0.05) - quantile(low_ours, 0.05);
  for (auto& t : res.motion.trans) t.z += delta;
  for (int64_t f = 0; f < T; ++f)
    for (int j = 0; j < kNumJoints; ++j) at(J, f, j) = at(J, f, j) + res.motion.trans[f];
  res.joints = std::move(J);
  q.floor_shift_m = delta;

  // Quality against the scaled source.
  double art_sum = 0, torso_sum = 0;
  int64_t art_n = 0, torso_n = 0;
  for (int c = 1; c < kNumJoints; ++c) {
    const int j = kParents[c];
    if (!have[c] || !have[j]) continue;
    BoneError b{std::string(kJointNames[j]) + "->" + std::string(kJointNames[c]), children[j].size() == 1, 0, 0};
    double sum = 0;
    for (int64_t f = 0; f < T; ++f) {
      const Vec3 ds_ = at(P, f, c) - at(P, f, j), dr = at(res.joints, f, c) - at(res.joints, f, j);
      const double cosang = std::clamp(dot(ds_, dr) / std::max(norm(ds_) * norm(dr), 1e-12), -1.0, 1.0);
      const double deg = std::acos(cosang) * (180.0 / M_PI);
      sum += deg;
      b.max_deg = std::max(b.max_deg, deg);
    }
    b.mean_deg = sum / double(T);
    if (b.articulated) {
      art_sum += sum, art_n += T;
      q.bone_max_deg = std::max(q.bone_max_deg, b.max_deg);
    } else {
      torso_sum += sum, torso_n += T;
    }
    q.bones.push_back(b);
  }
  q.bone_mean_deg = art_n ? art_sum / double(art_n) : 0;
  q.torso_mean_deg = torso_n ? torso_sum / double(torso_n) : 0;
  // The root trajectory at the hip centre, against the source before glitch repair; it
  // includes the feet-height shift.
  double root = 0, foot = 0, joint = 0;
  int64_t joint_n = 0;
  for (int64_t f = 0; f < T; ++f) {
    root += norm(hip_centre(res.joints, f) - hip_centre(raw, f));
    foot += std::abs(lowest_foot(res.joints, f) - lowest_foot(P, f));
    for (int j = 0; j < kNumJoints; ++j)
      if (have[j]) joint += norm(at(res.joints, f, j) - at(P, f, j)), ++joint_n;
  }
  q.root_error_m = root / double(T);
  q.foot_height_error_m = foot / double(T);
  q.joint_error_m = joint_n ? joint / double(joint_n) : 0;
  res.quality = std::move(q);
  return res;
}

}  // namespace teach::prepare
