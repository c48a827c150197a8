// AMASS motion clips (.npz with SMPL(-H/-X) axis-angle poses) and the 30 fps resampling that
// the released TEACH preprocessing applies to them (DEFINITIONS §2).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "teach/data/babel.h"

namespace teach::data {

// The 22 SMPL body joints are the first 66 pose numbers (axis-angle, 3 per joint); the rest
// (hands, jaw, eyes) is carried along but unused.
inline constexpr int kBodyJoints = 22;
inline constexpr int kBodyPoseDim = 3 * kBodyJoints;
// Clips shorter than this are dropped by the released preprocessing.
inline constexpr double kMinClipSeconds = 0.5;

struct AmassClip {
  std::vector<double> poses;  // frames x pose_dim, row-major; pose_dim = 156 (SMPL-H) or >= 66
  int64_t frames = 0;
  int pose_dim = 0;
  std::vector<double> trans;  // frames x 3, metres, AMASS world (Z-up)
  double fps = 0;
  std::vector<double> betas;
  std::string gender;
};

// Reads `poses`, `trans`, `mocap_framerate` (or `mocap_frame_rate`), `betas` and `gender`
// (0-d or one-element unicode or bytes) from an AMASS .npz and validates shapes and values.
// The frame rates that the released code corrects by file name (BMLhandball: 240;
// 20160930_50032 and 20161014_50033: 59) are corrected the same way.
AmassClip load_amass(const std::filesystem::path& path);

// Indices of the original frames kept when resampling to `target_fps`, as the released
// preprocessing does: floor(linspace(0, n-1, int(target_fps / fps * n))). Throws for clips
// under kMinClipSeconds and when fps < target_fps (the released code cannot upsample).
std::vector<int64_t> resample_indices(int64_t n_frames, double fps, double target_fps = 30);

// Sequence lengths for babel_pairs() from an AMASS root: for a BABEL sequence, the 30 fps frame
// count (resample_indices(frames, fps).size()) of root/feat_p, or, where that file does not
// exist, of root/feat_p without its first folder (BABEL's feat_p starts with a dataset name
// that some AMASS layouts lack); nullopt when neither exists (babel_pairs then uses
// int(dur * 30)). A file that exists but cannot be read or resampled is a teach::Error.
SequenceLengthFn amass_sequence_length(const std::filesystem::path& root);

// Writes `clip` as a format-faithful SMPL-H AMASS .npz: float64 poses T x 156 (zero-padded
// when pose_dim < 156), trans T x 3, dmpls T x 8 zeros, mocap_framerate 0-d float64, betas
// 16 (zero-padded), gender 0-d <U7. For tests and fixtures.
void write_amass_fixture(const std::filesystem::path& path, const AmassClip& clip);

}  // namespace teach::data
