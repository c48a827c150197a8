// The .npz files of a generated motion (DEFINITIONS §8):
// - the result: rots (T,22,3,3), transl (T,3), joints (T,22,3), texts, lengths, fps
//   (the SMPL-style format external benchmarks accept);
// - an AMASS-style clip: poses (T,66) axis-angle, trans, mocap_framerate, betas, gender.
// Both are stored (uncompressed) zip archives, built in memory (the server and the WebAssembly
// site send the bytes) and written atomically; load_result_npz reads the first back for `teach
// render`.
#pragma once

#include <filesystem>
#include <string>

#include "teach/body/motion_result.h"

namespace teach::io {

std::string result_npz_bytes(const body::MotionResult& m);
void save_result_npz(const std::filesystem::path& path, const body::MotionResult& m);
body::MotionResult load_result_npz(const std::filesystem::path& path);
std::string amass_npz_bytes(const body::MotionResult& m);
void save_amass_npz(const std::filesystem::path& path, const body::MotionResult& m);

}  // namespace teach::io
