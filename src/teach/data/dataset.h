// The prepared dataset that `teach prepare` writes and training/evaluation read: 30 fps motion
// on the SMPL body for every clip, texts, labelled segments, TEACH pairs, a train/val split by
// clip and the 135-D normalization statistics of the training pairs.
//
// File: an .npz with the members below plus `meta`, a JSON string that holds the format name
// and version, provenance, per-clip quality and a checksum (FNV-1a 64) over every other
// member's bytes. The per-frame members (rot6d, trans: nearly all of the bytes) are stored
// uncompressed so that training can read frames in place (FrameStorage::in_file), the rest
// deflated; files with every member deflated (written before) read the same. Reading checks
// the format, the version, every size against the others and the checksum, so a corrupted or
// truncated file is refused with one line. Writing is atomic, and the same inputs give
// byte-identical files.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "teach/formats/npy.h"

namespace teach::data {

inline constexpr const char* kDatasetFormat = "teach-dataset";
inline constexpr int kDatasetVersion = 1;

struct DatasetClip {
  std::string name;    // e.g. "cmu_cgspeed_daz/02_01"
  std::string text;    // the clip's description (labels.tsv) or empty for BABEL sequences
  std::string source;  // rig or dataset name
  int64_t start = 0;   // first frame in Dataset::rot6d / trans
  int64_t frames = 0;
  bool val = false;  // in the validation split
};

struct DatasetSegment {
  int32_t clip = 0;
  int64_t begin = 0, end = 0;  // clip frames, half-open
  std::string text;
};

// Where a pair comes from: two consecutive windows of one text (a BVH clip's or a labelled
// segment's), or two consecutive, differently labelled segments (BABEL's pairs, and a BVH
// corpus with frame-level labels, DEFINITIONS §3).
enum class PairSource { window, action_change };

// A TEACH pair inside one clip: action A = [a_begin, t_begin), the transition
// [t_begin, b_begin) (empty unless explicit), action B = [b_begin, b_end). The transition
// belongs to the second action (DEFINITIONS §3.7). `weight` is the pair's share of the
// training draws relative to the others (1 for every pair of a dataset written without
// weights: uniform draws).
struct DatasetPair {
  int32_t clip = 0;
  int64_t a_begin = 0, t_begin = 0, b_begin = 0, b_end = 0;
  std::string text_a, text_b;
  bool from_transition = false;
  PairSource source = PairSource::window;
  double weight = 1;
};
std::string_view to_string(PairSource s);
PairSource parse_pair_source(std::string_view s);

// Where load_dataset puts the per-frame arrays: in memory, or left in the file and read when
// asked, so that ranks on one machine share the page cache instead of each holding a copy
// (the file's frame members must be stored, as save_dataset writes them; a deflated file is
// read into memory either way).
enum class FrameStorage { memory, in_file };

class FrameFile;  // a dataset file's frame members, read in place (dataset.cpp)

struct Dataset {
  double fps = 30;
  std::vector<DatasetClip> clips;
  // In memory (empty when frame_file is set):
  std::vector<float> rot6d;                     // total frames x 22 x 6: global root + 21 local rotations, Z-up world
  std::vector<float> trans;                     // total frames x 3, metres
  std::shared_ptr<const FrameFile> frame_file;  // FrameStorage::in_file; shared by copies
  std::vector<DatasetSegment> segments;
  std::vector<DatasetPair> pairs;
  std::vector<double> mean, std;  // 135 each: statistics of the training pairs' features
  nlohmann::json meta;            // provenance and quality (written as given, plus format keys)

  int64_t total_frames() const;
  // Frames [first, first + n) from memory or the file: n x 132 rotations into `rot6d`, n x 3
  // translations into `trans`. Safe to call from several threads.
  void read_frames(int64_t first, int64_t n, float* rot6d, float* trans) const;
};

// The frames must be in memory.
void save_dataset(const std::filesystem::path& path, const Dataset& ds);
Dataset load_dataset(const std::filesystem::path& path, FrameStorage storage = FrameStorage::memory);
// load_dataset's checks on arrays already read from the npz; `file` labels the errors.
Dataset parse_dataset(const formats::NpyMap& arrays, const std::string& file);
// The checksum that `meta` records: FNV-1a 64 over every member but `meta` (name, then the
// member's .npy image), in name order.
uint64_t dataset_checksum(const formats::NpyMap& arrays);

// Deterministic split by clip name: FNV-1a of the name, val when hash % 100 < val_percent.
bool split_is_val(const std::string& clip_name, int val_percent);
uint64_t fnv1a64(const void* data, size_t n, uint64_t h = 1469598103934665603ull);

}  // namespace teach::data
