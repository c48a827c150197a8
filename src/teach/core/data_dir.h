// Where the library finds its files, relative to its own location (docs/INSTALL.md): the data
// folder (teach::data_dir() of the public API: models, the text encoder's weights, three.js, rig
// maps, label tables) and the folders its plugins may be in. Nothing is found at a path
// compiled in, so an installed tree (or a wheel, or a build tree) can be moved as a whole.
#pragma once

#include <filesystem>
#include <vector>

namespace teach {

// The folder of the program or shared library this code is linked into.
std::filesystem::path code_dir();

// Folders to look for plugins in, from the code's own folder and the program's: the folder, its
// teach/ and <parent>/lib/teach (installed), its parent and grandparent (a build tree's tests/
// and python/teach/).
std::vector<std::filesystem::path> plugin_dirs();

// A file of the data folder: data_dir() / rel, with a one-line error naming what it is for (and
// how to point the library elsewhere) when it is missing.
std::filesystem::path data_file(const std::filesystem::path& rel, const char* what);

}  // namespace teach
