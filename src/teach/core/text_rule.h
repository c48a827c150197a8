// One rule for the texts users give (actions, prompts, texts to encode), checked where they
// enter the library (generate::validate_actions, explain, encode_text): valid UTF-8, no Unicode
// control character (category Cc: U+0000-U+001F, U+007F-U+009F) but tab, and no bidirectional
// control (U+202A-U+202E, U+2066-U+2069), which would reorder what a terminal or a page shows.
// A tab becomes a space. docs/GENERATION.md states the rule.
#pragma once

#include <string>
#include <string_view>

namespace teach {

// The text with tabs as spaces; throws Error("<what> has the control character U+001B ...")
// or Error("<what> is not valid UTF-8 ...") naming the first offending character.
std::string checked_text(std::string_view text, const std::string& what);

}  // namespace teach
