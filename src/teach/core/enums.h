// The typed choices that cross modules: generation method, alignment at boundaries, export
// format, how close a prompt is to the model's training texts (teach/text/vocabulary.h). Each
// has its names in one table here; parse_* throws teach::Error listing the names.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "teach/core/error.h"
#include "teach/core/method.h"
#include "teach/teach.hpp"

namespace teach {

// Method, Align, Format and Verdict are the public API's (teach/teach.hpp); their names are here.

// Which turn about the vertical a motion is featurized in (its canonical frame; features/rfeats.h).
enum class Facing : uint8_t {
  heading,  // DEFINITIONS §2.3, the released code: the first frame's axis-angle heading
  travel,   // the first action's direction of travel, where it travels (travel_turn)
};

// The frame of a TEACH pair's second action (and of the past frames it is conditioned on).
enum class ActionFrame : uint8_t {
  shared,  // the released code: the first action's frame, the pair featurized as one motion
  travel,  // its own direction of travel (travel_angle over its frames); at generation, the
           // direction the previous action ended travelling in (next_action_angle)
};

namespace detail {
template <class E, size_t N>
struct Names {
  std::array<std::pair<E, std::string_view>, N> table;
  std::string_view what;
  constexpr std::string_view name(E e) const {
    for (const auto& [v, n] : table)
      if (v == e) return n;
    return "?";
  }
  E parse(std::string_view s) const {
    for (const auto& [v, n] : table)
      if (n == s) return v;
    std::string known;
    for (const auto& [v, n] : table) known += (known.empty() ? "" : ", ") + std::string(n);
    throw Error("unknown " + std::string(what) + " '" + printable(s) + "' (known: " + known + ")");
  }
};
// Method's names are its rows' (core/method.h).
inline constexpr Names<Method, kMethodTraits.size()> kMethods{
    [] {
      std::array<std::pair<Method, std::string_view>, kMethodTraits.size()> t{};
      for (size_t i = 0; i < t.size(); ++i) t[i] = {kMethodTraits[i].id, kMethodTraits[i].name};
      return t;
    }(),
    "method"};
inline constexpr Names<Align, 3> kAligns{
    {{{Align::full, "full"}, {Align::translation, "translation"}, {Align::none, "none"}}}, "alignment"};
inline constexpr Names<Format, 7> kFormats{{{{Format::npz, "npz"},
                                             {Format::amass, "amass"},
                                             {Format::bvh, "bvh"},
                                             {Format::glb, "glb"},
                                             {Format::html, "html"},
                                             {Format::mp4, "mp4"},
                                             {Format::gif, "gif"}}},
                                           "output format"};
inline constexpr Names<Verdict, 3> kVerdicts{
    {{{Verdict::known, "known"}, {Verdict::near, "near"}, {Verdict::far, "far"}}}, "verdict"};
}  // namespace detail

constexpr std::string_view to_string(Method m) { return detail::kMethods.name(m); }
constexpr std::string_view to_string(Align a) { return detail::kAligns.name(a); }
constexpr std::string_view to_string(Format f) { return detail::kFormats.name(f); }
constexpr std::string_view to_string(Verdict v) { return detail::kVerdicts.name(v); }
inline Method parse_method(std::string_view s) { return detail::kMethods.parse(s); }
inline Align parse_align(std::string_view s) { return detail::kAligns.parse(s); }
inline Format parse_format(std::string_view s) { return detail::kFormats.parse(s); }
// Every name, in table order (for --help texts and CLI11 checks).
template <class E>
std::vector<std::string> names_of() {
  std::vector<std::string> out;
  auto add = [&](const auto& table) {
    for (const auto& [v, n] : table.table) out.emplace_back(n);
  };
  if constexpr (std::is_same_v<E, Method>)
    add(detail::kMethods);
  else if constexpr (std::is_same_v<E, Align>)
    add(detail::kAligns);
  else if constexpr (std::is_same_v<E, Verdict>)
    add(detail::kVerdicts);
  else
    add(detail::kFormats);
  return out;
}

}  // namespace teach
