// The HTML viewer's stylesheet and code, kept as their own files (io/viewer/viewer.css,
// io/viewer/viewer.js: readable, lintable and testable as CSS/JavaScript) and compiled into
// the library by cmake/embed_text.cmake.
#pragma once

namespace teach::io {

extern const char kViewerCss[];
extern const char kViewerJs[];

}  // namespace teach::io
