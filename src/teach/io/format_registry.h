// The one format registry: every output format's name, file suffix, content type, file writer
// and in-memory writer, and whether the WebAssembly site offers it. The CLI (--formats),
// teach::save and the other public format functions, the server (its formats, content types and
// Accept header), the C API and the WebAssembly build all read it, so a new format is one entry
// here and its writer (docs/ARCHITECTURE.md, "Adding an export format").
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "teach/body/motion_result.h"

namespace teach::io {

struct FormatSpec {
  std::string name;          // "npz": --formats, requests, teach::Format's name for the built-ins
  std::string suffix;        // what a file of it ends with: ".npz", "_amass.npz" (longest match wins)
  std::string content_type;  // how the server sends it
  // Writes the file atomically (no partial file on failure); the motion is validated before.
  std::function<void(const std::filesystem::path&, const body::MotionResult&, const ExportOptions&)> write_file;
  // Its bytes in memory; empty for the formats written to files only (the videos).
  std::function<std::string(const body::MotionResult&, const ExportOptions&)> write_bytes;
  bool on_web = false;  // offered by the WebAssembly site (which has no video encoder)
};

// The built-ins, in teach::Format's order (npz, amass, bvh, glb, html, mp4, gif), then the
// registered ones in the order registered.
std::vector<FormatSpec> format_specs();
// Adds a format; its name and suffix must be new. Safe from any thread.
void register_format(FormatSpec spec);
// The format of a name, of a built-in, of a file name (by suffix); one-line errors list the names.
FormatSpec format_spec(std::string_view name);
FormatSpec format_spec(Format f);
FormatSpec format_spec_of_path(const std::filesystem::path& path);

// Validates the motion (every format, so that one a caller edited fails in one line) and writes.
void save_motion(const std::filesystem::path& path, const body::MotionResult& m, const FormatSpec& f,
                 const ExportOptions& opt = {});
std::string motion_bytes(const body::MotionResult& m, const FormatSpec& f, const ExportOptions& opt = {});

}  // namespace teach::io
