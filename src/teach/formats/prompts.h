// Reading a sequence of actions from the command line or a file:
// - arguments: "walk forward" 2.5 "sit down" 2 (text, seconds, ...);
// - FlowMDM json: {"text": [...], "lengths": [...]} (lengths in frames);
// - CSV: text,seconds per line (an optional header "text,seconds"; quotes allowed);
// - text lines: "text # seconds" ('#' lines without a number are comments).
// A file named "-" is standard input, its format told by its content.
//
// No torch: teach_core compiles this, and fuzz/fuzz_prompts.cpp runs it on arbitrary files.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace teach::generate {

// One instruction of a sequence: its text and duration in frames.
struct Action {
  std::string text;
  int64_t frames = 0;
};

std::vector<Action> actions_from_args(const std::vector<std::string>& args, double fps = 30);
std::vector<Action> actions_from_file(const std::filesystem::path& path, double fps = 30);
// Seconds -> frames (rounded), with a one-line error naming the bad value.
int64_t seconds_to_frames(const std::string& value, const std::string& where, double fps = 30);
int64_t seconds_to_frames(double seconds, const std::string& where, double fps = 30);

}  // namespace teach::generate
