// Parts of teach that need heavy shared libraries live in plugins loaded on first use, so that
// a command that never touches them does not pay for loading them (libzip + libcrypto and
// cairo + its X11/font stack cost ~5 ms of start-up each): libteach_zip.so (libzip: .npz
// files), libteach_media.so (cairo: MP4/GIF/PNG frames), libteach_gltf.so (tinygltf: GLB) and
// libteach_serve.so (cpp-httplib + libssl: teach serve). Built with
// -DTEACH_PLUGINS=OFF they are linked in instead (the WebAssembly build, static uses).
#pragma once

#include <string>

namespace teach {

// The symbol `name` of lib<plugin>.so, loaded once per process and kept: looked for in
// the folders of core/data_dir.h plugin_dirs(): beside the program or library that holds teach
// and its parent (a build tree), or its lib/teach (an install).
// A missing plugin or symbol is a one-line teach::Error that says what the plugin is for.
void* plugin_symbol(const std::string& plugin, const char* name, const std::string& purpose);

}  // namespace teach
