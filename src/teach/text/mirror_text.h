// The text of a mirrored motion (issue 19, the mirroring augmentation of teach/body/mirror.h):
// the words "left" and "right" exchanged.
//
// A word is a maximal run of letters (ASCII letters and the bytes of multi-byte UTF-8
// characters); anything else separates words, so "left-handed" becomes "right-handed" and
// "left," becomes "right,", while compounds such as "leftover" or "righteous" are left alone.
// Case is kept per word: left -> right, Left -> Right, LEFT -> RIGHT (any other mix of cases is
// treated as capitalized when its first letter is upper case, else as lower case).
#pragma once

#include <string>

namespace teach::text {

// Whether the text has a side word ("left" or "right" as a whole word, any case).
bool has_side_words(const std::string& text);

// The text with every side word swapped; the text unchanged when it has none.
std::string mirror_text(const std::string& text);

}  // namespace teach::text
