#include "teach/formats/bvh.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <set>

#include "teach/core/atomic_file.h"
#include "teach/core/error.h"
#include "teach/core/input_file.h"

namespace teach::formats {
namespace {

constexpr int kMaxDepth = 1000;  // deeper nesting is garbage, and would exhaust the stack
constexpr const char* kChannelNames[] = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) return false;
  return true;
}

enum class NumStatus { ok, not_a_number, not_finite };

// A whole token as a finite double (a leading '+' is accepted, as some exporters write it).
NumStatus parse_number(std::string_view tok, double& out) {
  if (tok.size() > 1 && tok[0] == '+' && tok[1] != '-' && tok[1] != '+') tok.remove_prefix(1);
  const auto [end, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), out);
  if (end != tok.data() + tok.size() || (ec != std::errc() && ec != std::errc::result_out_of_range))
    return NumStatus::not_a_number;
  if (ec == std::errc::result_out_of_range || !std::isfinite(out)) return NumStatus::not_finite;
  return NumStatus::ok;
}

struct Token {
  std::string_view text;
  int line;
};

class Parser {
 public:
  Parser(std::string_view text, const std::string& name) : text_(text), name_(name) {
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") text_.remove_prefix(3);  // UTF-8 byte order mark
  }

  Bvh parse() {
    read_hierarchy_tokens();
    if (toks_.empty()) fail(std::max(last_line_, 1), "empty file: expected HIERARCHY");
    if (!iequals(toks_[0].text, "HIERARCHY")) fail(toks_[0].line, "expected HIERARCHY, got " + shown(toks_[0].text));
    if (toks_.size() > 1 && toks_[1].line == toks_[0].line) fail(toks_[0].line, "unexpected text after HIERARCHY");
    at_ = 1;
    while (at_ < toks_.size()) {
      const Token& t = toks_[at_];
      if (iequals(t.text, "ROOT")) {
        ++at_;
        parse_joint(t, -1, 0);
      } else if (t.text == "}") {
        fail(t.line, "unbalanced braces: '}' without a matching '{'");
      } else if (iequals(t.text, "JOINT") || iequals(t.text, "OFFSET") || iequals(t.text, "CHANNELS")) {
        fail(t.line, str(t.text) + " outside a ROOT block (unbalanced braces?)");
      } else {
        fail(t.line, "unknown keyword " + shown(t.text));
      }
    }
    if (bvh_.joints.empty()) fail(motion_line_ ? motion_line_ : last_line_, "no ROOT joint in HIERARCHY");
    if (!motion_line_) fail(last_line_, "missing MOTION section");
    parse_motion();
    bvh_.source = name_;
    return std::move(bvh_);
  }

 private:
  [[noreturn]] void fail(int line, const std::string& what) const {
    throw Error(name_ + ":" + std::to_string(line) + ": " + what);
  }
  static std::string str(std::string_view s) { return std::string(s); }
  // A token quoted in a message, cut short so that junk input cannot flood it.
  static std::string shown(std::string_view s) { return "'" + str(s.substr(0, 40)) + (s.size() > 40 ? "...'" : "'"); }

  // Next raw line without its line end; false at the end of the text.
  bool next_line(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    std::size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) end = text_.size();
    line = text_.substr(pos_, end - pos_);
    pos_ = end + 1;
    ++line_no_;
    last_line_ = line_no_;
    return true;
  }

  static bool is_comment(std::string_view tok) { return tok[0] == '#' || tok.substr(0, 2) == "//"; }

  static std::vector<std::string_view> split(std::string_view line) {
    std::vector<std::string_view> out;
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && is_space(line[i])) ++i;
      const std::size_t b = i;
      while (i < line.size() && !is_space(line[i])) ++i;
      if (i > b) out.push_back(line.substr(b, i - b));
    }
    return out;
  }

  // Tokens of every line up to the MOTION line, which is remembered.
  void read_hierarchy_tokens() {
    std::string_view line;
    while (next_line(line)) {
      const auto toks = split(line);
      if (toks.empty() || is_comment(toks[0])) continue;
      if (iequals(toks[0], "MOTION")) {
        if (toks.size() != 1) fail(line_no_, "unexpected text after MOTION");
        motion_line_ = line_no_;
        return;
      }
      for (auto t : toks) toks_.push_back({t, line_no_});
    }
  }

  // The tokens after keyword `kw` (at at_ - 1) on its line; advances past them.
  std::vector<Token> args_of(const Token& kw, bool stop_at_brace = false) {
    std::vector<Token> args;
    while (at_ < toks_.size() && toks_[at_].line == kw.line && !(stop_at_brace && toks_[at_].text == "{"))
      args.push_back(toks_[at_++]);
    return args;
  }

  Vec3 parse_offset(const Token& kw) {
    const auto args = args_of(kw);
    if (args.size() != 3) fail(kw.line, "OFFSET needs 3 numbers, got " + std::to_string(args.size()));
    Vec3 v;
    for (int k = 0; k < 3; ++k) {
      const NumStatus s = parse_number(args[k].text, v[k]);
      if (s == NumStatus::not_a_number) fail(kw.line, "OFFSET value " + shown(args[k].text) + " is not a number");
      if (s == NumStatus::not_finite) fail(kw.line, "OFFSET value " + shown(args[k].text) + " is not finite");
    }
    return v;
  }

  std::vector<BvhChannel> parse_channels(const Token& kw) {
    const auto args = args_of(kw);
    if (args.empty()) fail(kw.line, "CHANNELS needs a count");
    int count = -1;
    const auto c = args[0].text;
    const auto [end, ec] = std::from_chars(c.data(), c.data() + c.size(), count);
    if (ec != std::errc() || end != c.data() + c.size() || count < 0 || count > 6)
      fail(kw.line, "bad CHANNELS count " + shown(c) + " (expected 0 to 6)");
    if (int(args.size()) - 1 != count)
      fail(kw.line,
           "CHANNELS declares " + std::to_string(count) + " channels but lists " + std::to_string(args.size() - 1));
    std::vector<BvhChannel> out;
    for (int k = 1; k <= count; ++k) {
      int found = -1;
      for (int n = 0; n < 6; ++n)
        if (iequals(args[k].text, kChannelNames[n])) found = n;
      if (found < 0) fail(kw.line, "unknown channel " + shown(args[k].text));
      const auto ch = BvhChannel(found);
      for (auto prev : out)
        if (prev == ch) fail(kw.line, "duplicate channel '" + str(args[k].text) + "'");
      out.push_back(ch);
    }
    return out;
  }

  void expect_open_brace(int line, const std::string& what) {
    if (at_ >= toks_.size() || toks_[at_].text != "{") fail(line, "expected '{' after " + what);
    ++at_;
  }

  // A ROOT or JOINT block; `kw` is its keyword, already consumed.
  void parse_joint(const Token& kw, int parent, int depth) {
    if (depth > kMaxDepth) fail(kw.line, "hierarchy nested too deeply");
    const auto name_toks = args_of(kw, /*stop_at_brace=*/true);
    if (name_toks.empty()) fail(kw.line, str(kw.text) + " without a name");
    std::string name;
    for (const auto& t : name_toks) name += (name.empty() ? "" : " ") + str(t.text);
    if (!names_.insert(name).second) fail(kw.line, "duplicate joint name '" + name + "'");
    const int index = int(bvh_.joints.size());
    bvh_.joints.push_back({name, parent, {}, {}, std::nullopt});
    expect_open_brace(kw.line, str(kw.text) + " " + name);

    bool has_offset = false, has_channels = false, has_children = false;
    while (true) {
      if (at_ >= toks_.size())
        fail(motion_line_ ? motion_line_ : last_line_, "unbalanced braces: joint '" + name + "' is not closed before " +
                                                           (motion_line_ ? "MOTION" : "the end of the file"));
      const Token t = toks_[at_++];
      BvhJoint& j = bvh_.joints[index];  // re-taken each pass: child joints grow the vector
      if (iequals(t.text, "OFFSET")) {
        if (has_offset) fail(t.line, "second OFFSET in joint '" + name + "'");
        j.offset = parse_offset(t);
        has_offset = true;
      } else if (iequals(t.text, "CHANNELS")) {
        if (has_channels) fail(t.line, "second CHANNELS in joint '" + name + "'");
        if (has_children) fail(t.line, "CHANNELS of joint '" + name + "' after its child joints");
        j.channels = parse_channels(t);
        has_channels = true;
      } else if (iequals(t.text, "JOINT")) {
        if (!has_channels) fail(t.line, "joint '" + name + "' has a child before its CHANNELS");
        has_children = true;
        parse_joint(t, index, depth + 1);
      } else if (iequals(t.text, "End")) {
        if (j.end_site) fail(t.line, "second End Site in joint '" + name + "'");
        j.end_site = parse_end_site(t);
      } else if (t.text == "}") {
        if (!has_offset) fail(t.line, "joint '" + name + "' has no OFFSET");
        if (!has_channels) fail(t.line, "joint '" + name + "' has no CHANNELS");
        return;
      } else if (t.text == "{") {
        fail(t.line, "unbalanced braces: unexpected '{' in joint '" + name + "'");
      } else if (iequals(t.text, "ROOT") || iequals(t.text, "HIERARCHY")) {
        fail(t.line, str(t.text) + " inside joint '" + name + "' (unbalanced braces?)");
      } else {
        fail(t.line, "unknown keyword " + shown(t.text) + " in joint '" + name + "'");
      }
    }
  }

  Vec3 parse_end_site(const Token& kw) {
    const auto rest = args_of(kw, /*stop_at_brace=*/true);
    if (rest.size() != 1 || !iequals(rest[0].text, "Site")) fail(kw.line, "expected 'End Site'");
    expect_open_brace(kw.line, "End Site");
    if (at_ >= toks_.size() || !iequals(toks_[at_].text, "OFFSET"))
      fail(at_ < toks_.size() ? toks_[at_].line : kw.line, "End Site needs an OFFSET");
    const Vec3 v = parse_offset(toks_[at_++]);
    if (at_ >= toks_.size() || toks_[at_].text != "}")
      fail(at_ < toks_.size() ? toks_[at_].line : kw.line, "unbalanced braces: End Site block not closed");
    ++at_;
    return v;
  }

  // The next non-blank, non-comment line; false at the end of the text.
  bool next_content_line(std::string_view& line) {
    while (next_line(line)) {
      std::size_t i = 0;
      while (i < line.size() && is_space(line[i])) ++i;
      if (i == line.size() || line[i] == '#' || line.substr(i, 2) == "//") continue;
      line = line.substr(i);
      while (!line.empty() && is_space(line.back())) line.remove_suffix(1);
      return true;
    }
    return false;
  }

  // "Key: value" header line of the MOTION section; returns the value text.
  std::string_view header_value(std::string_view key) {
    std::string_view line;
    if (!next_content_line(line)) fail(last_line_, "missing '" + str(key) + ":' line after MOTION");
    const std::size_t colon = line.find(':');
    std::string_view k = line.substr(0, colon);
    while (!k.empty() && is_space(k.back())) k.remove_suffix(1);
    // Compare ignoring runs of blanks inside the key ("Frame Time", "Frame  Time").
    const auto words = split(k);
    std::string joined;
    for (auto w : words) joined += (joined.empty() ? "" : " ") + str(w);
    if (colon == std::string_view::npos || !iequals(joined, key))
      fail(line_no_, "expected '" + str(key) + ": ...', got " + shown(line));
    std::string_view v = line.substr(colon + 1);
    while (!v.empty() && is_space(v.front())) v.remove_prefix(1);
    return v;
  }

  void parse_motion() {
    const std::string_view frames_text = header_value("Frames");
    int64_t frames = -1;
    const auto [fend, fec] = std::from_chars(frames_text.data(), frames_text.data() + frames_text.size(), frames);
    if (fec != std::errc() || fend != frames_text.data() + frames_text.size() || frames < 0)
      fail(line_no_, "bad frame count " + shown(frames_text));
    const int frames_line = line_no_;

    const std::string_view time_text = header_value("Frame Time");
    double frame_time = 0;
    const NumStatus ts = parse_number(time_text, frame_time);
    if (ts != NumStatus::ok) fail(line_no_, "bad Frame Time " + shown(time_text));
    if (frame_time <= 0) fail(line_no_, "Frame Time must be positive, got " + str(time_text));

    const int channels = bvh_.num_channels();
    if (channels == 0 && frames > 0) fail(frames_line, "frames given but no joint has channels");
    bvh_.frames = frames;
    bvh_.frame_time = frame_time;
    // Reserve only what the remaining text could possibly hold (2 bytes per value at least), so
    // an absurd Frames: count cannot trigger a huge allocation.
    const uint64_t possible = (text_.size() - std::min(pos_, text_.size())) / 2 + 1;
    if (uint64_t(frames) <= possible / std::max(channels, 1)) bvh_.motion.reserve(std::size_t(frames * channels));

    int64_t rows = 0;
    std::string_view line;
    while (next_content_line(line)) {
      if (rows == frames)
        fail(line_no_, "more frame rows than 'Frames: " + std::to_string(frames) + "' (frame count mismatch)");
      int count = 0;
      std::size_t i = 0;
      while (i < line.size()) {
        while (i < line.size() && is_space(line[i])) ++i;
        const std::size_t b = i;
        while (i < line.size() && !is_space(line[i])) ++i;
        if (i == b) break;
        const std::string_view tok = line.substr(b, i - b);
        if (count == channels)
          fail(line_no_, "frame " + std::to_string(rows) + " has more than the " + std::to_string(channels) +
                             " values the hierarchy declares");
        double v = 0;
        const NumStatus s = parse_number(tok, v);
        if (s == NumStatus::not_a_number)
          fail(line_no_, "frame " + std::to_string(rows) + " value " + std::to_string(count) + " " + shown(tok) +
                             " is not a number");
        if (s == NumStatus::not_finite)
          fail(line_no_, "frame " + std::to_string(rows) + " value " + std::to_string(count) + " " + shown(tok) +
                             " is not finite");
        bvh_.motion.push_back(v);
        ++count;
      }
      if (count != channels)
        fail(line_no_, "frame " + std::to_string(rows) + " has " + std::to_string(count) + " values, expected " +
                           std::to_string(channels));
      ++rows;
    }
    if (rows != frames)
      fail(frames_line, "frame count mismatch: 'Frames: " + std::to_string(frames) + "' but the file has " +
                            std::to_string(rows) + " frame rows");
  }

  std::string_view text_;
  const std::string& name_;
  std::size_t pos_ = 0;
  int line_no_ = 0, last_line_ = 0, motion_line_ = 0;
  std::vector<Token> toks_;
  std::size_t at_ = 0;
  std::set<std::string> names_;
  Bvh bvh_;
};

std::string label(const Bvh& b) { return b.source.empty() ? "BVH" : b.source; }

// Structure checks shared by FK and the writer (cheap: no pass over the motion values).
void check_structure(const Bvh& bvh, const std::string& who) {
  if (bvh.joints.empty()) throw Error(who + ": no joints");
  std::vector<int> stack;  // ancestors of the current joint in depth-first order
  for (std::size_t j = 0; j < bvh.joints.size(); ++j) {
    const BvhJoint& joint = bvh.joints[j];
    const int p = joint.parent;
    if (p < -1 || p >= int(j))
      throw Error(who + ": joint '" + joint.name + "' has parent " + std::to_string(p) + " (must precede it)");
    while (!stack.empty() && stack.back() != p) stack.pop_back();
    if (p >= 0 && stack.empty())
      throw Error(who + ": joint '" + joint.name + "' breaks the depth-first order of the hierarchy");
    stack.push_back(int(j));
    if (joint.channels.size() > 6) throw Error(who + ": joint '" + joint.name + "' has more than 6 channels");
  }
  if (bvh.frames < 0) throw Error(who + ": negative frame count");
  const uint64_t want = uint64_t(bvh.frames) * uint64_t(bvh.num_channels());
  if (bvh.motion.size() != want)
    throw Error(who + ": motion holds " + std::to_string(bvh.motion.size()) + " values, expected " +
                std::to_string(bvh.frames) + " frames x " + std::to_string(bvh.num_channels()) + " channels");
}

bool valid_name(const std::string& n) {
  if (n.empty() || n.front() == ' ' || n.back() == ' ' || n.find("  ") != std::string::npos) return false;
  for (unsigned char c : n)
    if (c < 0x20 || c == 0x7F || c == '{' || c == '}') return false;
  return true;
}

void append_fixed(std::string& out, double v) {
  char buf[400];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, 6);
  out.append(buf, r.ptr);
}

void append_vec(std::string& out, const Vec3& v) {
  for (int k = 0; k < 3; ++k) {
    out += ' ';
    append_fixed(out, v[k]);
  }
}

void check_finite(double v, const std::string& who, const std::string& what) {
  if (!std::isfinite(v)) throw Error(who + ": non-finite " + what);
}

void pose_frame(const Bvh& bvh, std::span<const double> row, BvhPositionChannels positions, BvhPose& pose) {
  const std::size_t n = bvh.joints.size();
  pose.positions.resize(n);
  pose.rotations.resize(n);
  pose.end_sites.resize(n);
  std::size_t c = 0;
  for (std::size_t j = 0; j < n; ++j) {
    const BvhJoint& joint = bvh.joints[j];
    Vec3 t = joint.offset;
    Mat3 r;
    for (BvhChannel ch : joint.channels) {
      const double v = row[c++];
      if (is_rotation(ch))
        r = r * axis_rotation(channel_axis(ch), deg_to_rad(v));
      else if (positions == BvhPositionChannels::replace_offset)
        t[channel_axis(ch)] = v;
      else
        t[channel_axis(ch)] += v;
    }
    if (joint.parent < 0) {
      pose.rotations[j] = r;
      pose.positions[j] = t;
    } else {
      const Mat3& gp = pose.rotations[joint.parent];
      pose.rotations[j] = gp * r;
      pose.positions[j] = pose.positions[joint.parent] + gp * t;
    }
    pose.end_sites[j] = joint.end_site ? pose.positions[j] + pose.rotations[j] * *joint.end_site : pose.positions[j];
  }
}

}  // namespace

const char* channel_name(BvhChannel c) { return kChannelNames[int(c)]; }

int Bvh::num_channels() const {
  int n = 0;
  for (const auto& j : joints) n += int(j.channels.size());
  return n;
}

int Bvh::find_joint(std::string_view name) const {
  for (std::size_t j = 0; j < joints.size(); ++j)
    if (joints[j].name == name) return int(j);
  return -1;
}

std::span<const double> Bvh::frame(int64_t f) const {
  const std::size_t c = std::size_t(num_channels());
  if (f < 0 || f >= frames || motion.size() < std::size_t(frames) * c)
    throw Error(label(*this) + ": frame " + std::to_string(f) + " out of range (" + std::to_string(frames) +
                " frames)");
  return std::span<const double>(motion).subspan(std::size_t(f) * c, c);
}

Bvh parse_bvh(std::string_view text, const std::string& name) { return Parser(text, name).parse(); }

Bvh load_bvh(const std::filesystem::path& path) { return parse_bvh(read_input(path, InputKind::bvh), path.string()); }

std::string format_bvh(const Bvh& bvh) {
  const std::string who = label(bvh);
  check_structure(bvh, who);
  std::set<std::string> names;
  for (const auto& j : bvh.joints) {
    if (!valid_name(j.name)) throw Error(who + ": joint name '" + j.name + "' cannot be written to BVH");
    if (!names.insert(j.name).second) throw Error(who + ": duplicate joint name '" + j.name + "'");
    for (int k = 0; k < 3; ++k) check_finite(j.offset[k], who, "OFFSET of joint '" + j.name + "'");
    for (std::size_t a = 0; a < j.channels.size(); ++a)
      for (std::size_t b = 0; b < a; ++b)
        if (j.channels[a] == j.channels[b]) throw Error(who + ": duplicate channel in joint '" + j.name + "'");
    if (j.end_site)
      for (int k = 0; k < 3; ++k) check_finite((*j.end_site)[k], who, "End Site of joint '" + j.name + "'");
  }
  if (!std::isfinite(bvh.frame_time) || bvh.frame_time <= 0)
    throw Error(who + ": Frame Time must be positive and finite");
  for (std::size_t i = 0; i < bvh.motion.size(); ++i)
    if (!std::isfinite(bvh.motion[i])) throw Error(who + ": non-finite motion value at index " + std::to_string(i));

  std::string out = "HIERARCHY\n";
  const int n = int(bvh.joints.size());
  // Close blocks as the depth-first walk climbs back up; `open` holds the open joints.
  std::vector<int> open;
  auto indent = [&](std::size_t depth) { out.append(depth, '\t'); };
  auto close_to = [&](int parent) {
    while (!open.empty() && open.back() != parent) {
      open.pop_back();
      indent(open.size());
      out += "}\n";
    }
  };
  for (int j = 0; j < n; ++j) {
    const BvhJoint& joint = bvh.joints[j];
    close_to(joint.parent);
    const std::size_t d = open.size();
    indent(d);
    out += (joint.parent < 0 ? "ROOT " : "JOINT ") + joint.name + "\n";
    indent(d);
    out += "{\n";
    indent(d + 1);
    out += "OFFSET";
    append_vec(out, joint.offset);
    out += "\n";
    indent(d + 1);
    out += "CHANNELS " + std::to_string(joint.channels.size());
    for (BvhChannel c : joint.channels) out += std::string(" ") + channel_name(c);
    out += "\n";
    if (joint.end_site) {
      indent(d + 1);
      out += "End Site\n";
      indent(d + 1);
      out += "{\n";
      indent(d + 2);
      out += "OFFSET";
      append_vec(out, *joint.end_site);
      out += "\n";
      indent(d + 1);
      out += "}\n";
    }
    open.push_back(j);
  }
  close_to(-1);

  out += "MOTION\nFrames: " + std::to_string(bvh.frames) + "\nFrame Time: ";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, bvh.frame_time);  // shortest exact form
  out.append(buf, r.ptr);
  out += "\n";
  const std::size_t c = std::size_t(bvh.num_channels());
  out.reserve(out.size() + bvh.motion.size() * 12);  // "-123.456789 " is the typical value
  for (int64_t f = 0; f < bvh.frames; ++f) {
    for (std::size_t k = 0; k < c; ++k) {
      if (k) out += ' ';
      append_fixed(out, bvh.motion[std::size_t(f) * c + k]);
    }
    out += "\n";
  }
  return out;
}

void write_bvh(const std::filesystem::path& path, const Bvh& bvh) {
  std::string text;
  try {
    text = format_bvh(bvh);
  } catch (const Error& e) {
    throw Error(path.string() + ": cannot write: " + e.what());
  }
  write_file_atomic(path, text);
}

BvhPose bvh_global_positions(const Bvh& bvh, int64_t frame, BvhPositionChannels positions) {
  check_structure(bvh, label(bvh));
  BvhPose pose;
  pose_frame(bvh, bvh.frame(frame), positions, pose);
  return pose;
}

std::vector<BvhPose> bvh_global_positions(const Bvh& bvh, BvhPositionChannels positions) {
  check_structure(bvh, label(bvh));
  std::vector<BvhPose> poses(std::size_t(bvh.frames));
  for (int64_t f = 0; f < bvh.frames; ++f) pose_frame(bvh, bvh.frame(f), positions, poses[std::size_t(f)]);
  return poses;
}

}  // namespace teach::formats
