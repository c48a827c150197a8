// npy/npz reader and writer: round trips, cross-checks against Debian's numpy, malformed input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "teach/core/error.h"
#include "teach/core/input_file.h"
#include "teach/formats/npy.h"
#include "teach/formats/zip_archive.h"
#include "test_util.h"

using namespace teach::formats;

namespace teach::data {
namespace {

namespace fs = std::filesystem;
using teach::test::TempDir;

const char* kNpzCheck = "tests/ref/npz_check.py";

std::string hex(std::string_view s) {
  static const char* d = "0123456789abcdef";
  std::string out;
  for (unsigned char c : s) {
    out += d[c >> 4];
    out += d[c & 15];
  }
  return out;
}

// The same text npz_check.py's `dump` prints for an archive holding `m`.
std::string dump(const NpyMap& m) {
  std::string out;
  for (const auto& [name, a] : m) {
    std::string shape = a.shape.empty() ? "-" : "";
    for (std::size_t i = 0; i < a.shape.size(); ++i) shape += (i ? "x" : "") + std::to_string(a.shape[i]);
    std::vector<std::string> vals;
    if (a.is_string()) {
      for (const auto& s : a.to_strings()) vals.push_back(hex(s));
    } else if (a.dtype == formats::NpyType::f8 || a.dtype == formats::NpyType::f4) {
      for (std::size_t i = 0; i < a.data.size(); i += a.item_size) {
        uint64_t bits = 0;
        std::memcpy(&bits, &a.data[i], a.item_size);
        vals.push_back(std::to_string(bits));
      }
    } else {
      for (int64_t v : a.to_int64s()) vals.push_back(std::to_string(v));
    }
    std::string joined;
    for (std::size_t i = 0; i < vals.size(); ++i) joined += (i ? "," : "") + vals[i];
    out += name + ";" + a.descr() + ";" + shape + ";" + joined + "\n";
  }
  return out;
}

// One array of every supported dtype, including awkward values.
NpyMap sample_arrays() {
  NpyMap m;
  const double f8[] = {0.1, -2.5, 1e-300, M_PI, 6.02e23, -0.0, std::numeric_limits<double>::denorm_min()};
  m["f8"] = NpyArray::from_f8({7}, f8);
  const float f4[] = {1.5f, -0.1f, 3e38f, 0.0f, 1e-40f, 7.25f};
  m["f4"] = NpyArray::from_f4({2, 3}, f4);
  const int32_t i4[] = {std::numeric_limits<int32_t>::min(), -1, 0, std::numeric_limits<int32_t>::max()};
  m["i4"] = NpyArray::from_i4({2, 2}, i4);
  const int64_t i8[] = {std::numeric_limits<int64_t>::min(), 42, std::numeric_limits<int64_t>::max()};
  m["i8"] = NpyArray::from_i8({3}, i8);
  const uint8_t u1[] = {0, 128, 255};
  m["u1"] = NpyArray::from_u1({3, 1}, u1);
  m["b1"] = NpyArray::from_b1({2}, {true, false});
  const std::string gender[] = {"neutral"};
  m["gender"] = NpyArray::from_unicode({}, gender);
  const std::string words[] = {"", "h\xC3\xA9llo", "\xE6\x97\xA5\xE6\x9C\xAC", "\xF0\x9F\x98\x80"};
  m["words"] = NpyArray::from_unicode({2, 2}, words);
  const std::string raw[] = {"male", "female"};
  m["raw"] = NpyArray::from_bytes({2}, raw);
  m["empty"] = NpyArray::from_f8({0, 3}, std::span<const double>());
  const double one[] = {120.0};
  m["scalar"] = NpyArray::from_f8({}, one);
  return m;
}

void expect_same(const NpyMap& a, const NpyMap& b) {
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [k, x] : a) {
    ASSERT_TRUE(b.count(k)) << k;
    const NpyArray& y = b.at(k);
    EXPECT_EQ(x.dtype, y.dtype) << k;
    EXPECT_EQ(x.item_size, y.item_size) << k;
    EXPECT_EQ(x.shape, y.shape) << k;
    EXPECT_EQ(x.data, y.data) << k;
  }
}

// A raw .npy image with the given header dict and payload (version `major`.0).
std::vector<uint8_t> raw_npy(const std::string& dict, const std::string& payload, int major = 1) {
  std::string header = dict + "\n";
  std::vector<uint8_t> out = {0x93, 'N', 'U', 'M', 'P', 'Y', uint8_t(major), 0};
  const uint32_t len = uint32_t(header.size());
  for (int k = 0; k < (major == 1 ? 2 : 4); ++k) out.push_back(uint8_t(len >> (8 * k)));
  out.insert(out.end(), header.begin(), header.end());
  out.insert(out.end(), payload.begin(), payload.end());
  return out;
}

std::string f8_payload(int n) { return std::string(std::size_t(n) * 8, '\0'); }

void expect_npy_error(const std::vector<uint8_t>& bytes, const std::string& needle) {
  try {
    read_npy(bytes, "bad.npy");
    ADD_FAILURE() << "no error; expected one mentioning: " << needle;
  } catch (const teach::Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    EXPECT_NE(msg.find("bad.npy"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

void expect_npz_error(const fs::path& p, const std::string& needle) {
  try {
    load_npz(p);
    ADD_FAILURE() << "no error; expected one mentioning: " << needle;
  } catch (const teach::Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

// An .npz whose single member `name` holds `bytes`, written by Python's zipfile (so malformed
// members can be packed without our writer's checks).
void python_zip(const fs::path& p, const std::string& name, const std::vector<uint8_t>& bytes) {
  const std::string cmd = std::string(TEACH_SYSTEM_PYTHON) +
                          " -c \"import sys, zipfile; z = zipfile.ZipFile(sys.argv[1], 'w'); "
                          "z.writestr(sys.argv[2], bytes.fromhex(sys.argv[3])); z.close()\" " +
                          p.string() + " " + name + " '" +
                          hex(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size())) + "'";
  int status = -1;
  teach::test::run_command(cmd, &status);
  ASSERT_EQ(status, 0) << cmd;
}

void write_bytes(const fs::path& p, const std::string& b) { teach::test::write_text(p, b); }

// ---- round trips ----

TEST(Npz, RoundTripStored) {
  TempDir dir;
  const NpyMap m = sample_arrays();
  write_npz(dir / "a.npz", m, false);
  expect_same(m, load_npz(dir / "a.npz"));
}

TEST(Npz, RoundTripDeflated) {
  TempDir dir;
  const NpyMap m = sample_arrays();
  write_npz(dir / "a.npz", m, true);
  expect_same(m, load_npz(dir / "a.npz"));
}

TEST(Npz, StoredMembersAreReadInPlace) {
  // Members named as stored stay uncompressed in a deflated archive and can be read at any
  // offset without loading them; numpy reads the mixed archive too.
  TempDir dir;
  const NpyMap m = sample_arrays();
  const std::vector<std::string> stored = {"f8"};
  write_npz(dir / "m.npz", m, true, stored);
  expect_same(m, load_npz(dir / "m.npz"));
  EXPECT_EQ(teach::test::run_python(kNpzCheck, "dump " + (dir / "m.npz").string()), dump(m));
  auto f8 = open_stored_member(dir / "m.npz", "f8.npy", "m.npz:f8");
  ASSERT_TRUE(f8);
  const auto image = serialize_npy(m.at("f8"));
  ASSERT_EQ(f8->size(), image.size());
  std::size_t offset = 0;
  const auto header = read_npy_header(image, "f8", offset);
  EXPECT_EQ(header.shape, m.at("f8").shape);
  EXPECT_TRUE(header.data.empty());
  EXPECT_EQ(serialize_npy_header(header).size(), offset);
  double x[2];
  f8->read(offset + 3 * sizeof(double), x, sizeof x);  // elements 3 and 4, after a seek
  EXPECT_EQ(x[0], M_PI);
  EXPECT_EQ(x[1], 6.02e23);
  f8->read(offset, x, sizeof(double));  // and back
  EXPECT_EQ(x[0], 0.1);
  try {
    f8->read(image.size() - 4, x, 8);
    ADD_FAILURE() << "read past the member's end";
  } catch (const teach::Error& e) {
    EXPECT_NE(std::string(e.what()).find("past the member's end"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(open_stored_member(dir / "m.npz", "f4.npy", "m.npz:f4"));  // deflated
  EXPECT_FALSE(open_stored_member(dir / "m.npz", "nope.npy", "m.npz:nope"));
  EXPECT_THROW(open_stored_member(dir / "absent.npz", "f8.npy", "absent"), teach::Error);
}

TEST(Npz, DeflatedIsSmallerForRedundantData) {
  TempDir dir;
  const std::vector<double> zeros(100000, 0.0);
  NpyMap m;
  m["z"] = NpyArray::from_f8({100000}, zeros);
  write_npz(dir / "s.npz", m, false);
  write_npz(dir / "d.npz", m, true);
  EXPECT_LT(fs::file_size(dir / "d.npz") * 50, fs::file_size(dir / "s.npz"));
  expect_same(m, load_npz(dir / "d.npz"));
}

TEST(Npz, NumpyReadsWhatWeWrite) {
  TempDir dir;
  const NpyMap m = sample_arrays();
  for (bool compress : {false, true}) {
    const fs::path p = dir / (compress ? "c.npz" : "s.npz");
    write_npz(p, m, compress);
    EXPECT_EQ(teach::test::run_python(kNpzCheck, "dump " + p.string()), dump(m)) << "compress=" << compress;
  }
}

TEST(Npz, WeReadWhatNumpyWrites) {
  TempDir dir;
  for (const char* compressed : {"0", "1"}) {
    const fs::path p = dir / (std::string("np") + compressed + ".npz");
    teach::test::run_python(kNpzCheck, "write " + p.string() + " " + compressed);
    const NpyMap m = load_npz(p);
    EXPECT_EQ(dump(m), teach::test::run_python(kNpzCheck, "dump " + p.string()));
    // Spot-check the typed accessors against the values npz_check.py wrote.
    EXPECT_EQ(m.at("f8").to_doubles()[3], M_PI);
    EXPECT_EQ(m.at("f4").to_floats()[1], 1.0f / 7.0f);
    EXPECT_EQ(m.at("i4").to_int64s()[0], std::numeric_limits<int32_t>::min());
    EXPECT_EQ(m.at("gender").scalar_string(), "female");
    EXPECT_EQ(m.at("gender").descr(), "<U6");
    EXPECT_EQ(m.at("words").to_strings()[3], "\xF0\x9F\x98\x80");
    EXPECT_EQ(m.at("bytes").to_strings()[1], "female");
    EXPECT_DOUBLE_EQ(m.at("scalar").scalar_double(), 29.97);
    EXPECT_EQ(m.at("empty").shape, (std::vector<int64_t>{0, 3}));
    EXPECT_TRUE(m.at("empty").to_doubles().empty());
  }
}

TEST(Npz, EmptyArchive) {
  TempDir dir;
  write_npz(dir / "e.npz", {}, true);
  EXPECT_TRUE(load_npz(dir / "e.npz").empty());
  EXPECT_EQ(teach::test::run_python(kNpzCheck, "dump " + (dir / "e.npz").string()), "");
}

TEST(Npz, OnlySelectedMembersAreParsed) {
  TempDir dir;
  teach::test::run_python(kNpzCheck, "pickle " + (dir / "p.npz").string());
  const std::string keep[] = {"ok"};
  const NpyMap m = load_npz(dir / "p.npz", keep);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m.at("ok").to_doubles(), (std::vector<double>{0, 1, 2}));
  EXPECT_EQ(m.at("ok").name, (dir / "p.npz").string() + ":ok");
}

TEST(Npy, LoadsFormatVersions1To3FromNumpy) {
  TempDir dir;
  teach::test::run_python(kNpzCheck, "npy " + dir.path().string());
  for (const char* v : {"v1.npy", "v2.npy", "v3.npy"}) {
    const NpyArray a = load_npy(dir / v);
    EXPECT_EQ(a.dtype, formats::NpyType::f4) << v;
    EXPECT_EQ(a.shape, (std::vector<int64_t>{3, 2})) << v;
    EXPECT_EQ(a.to_doubles(), (std::vector<double>{-2.5, -1.5, -0.5, 0.5, 1.5, 2.5})) << v;
  }
}

TEST(Npy, SerializeMatchesNumpyLayout) {
  const double v[] = {1, 2, 3, 4, 5, 6};
  const auto bytes = serialize_npy(NpyArray::from_f8({2, 3}, v));
  const std::string head(bytes.begin(), bytes.begin() + 10 + bytes[8]);
  EXPECT_EQ((bytes[8] + 10) % 64, 0);  // data aligned to 64 bytes like numpy
  EXPECT_NE(head.find("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }"), std::string::npos);
  EXPECT_EQ(head.back(), '\n');
  const NpyArray back = read_npy(bytes, "x");
  EXPECT_EQ(back.to_doubles(), std::vector<double>(std::begin(v), std::end(v)));
}

TEST(Npy, TypedAccessorsConvertAndRefuse) {
  const int32_t iv[] = {1, -2, 3};
  const NpyArray ints = NpyArray::from_i4({3}, iv);
  EXPECT_EQ(ints.to_doubles(), (std::vector<double>{1, -2, 3}));
  EXPECT_EQ(ints.to_floats(), (std::vector<float>{1, -2, 3}));
  const double dv[] = {0.5};
  NpyArray floats = NpyArray::from_f8({1}, dv);
  floats.name = "arr";
  EXPECT_EQ(floats.scalar_double(), 0.5);
  try {
    floats.to_int64s();
    ADD_FAILURE();
  } catch (const teach::Error& e) {
    EXPECT_NE(std::string(e.what()).find("arr: expected integers, got dtype '<f8'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(floats.to_strings(), teach::Error);
  EXPECT_THROW(floats.scalar_string(), teach::Error);
  const std::string s[] = {"a", "b"};
  const NpyArray strs = NpyArray::from_unicode({2}, s);
  EXPECT_THROW(strs.to_doubles(), teach::Error);
  EXPECT_THROW(strs.scalar_string(), teach::Error);  // two elements
  EXPECT_EQ(NpyArray::from_b1({2}, {true, false}).to_doubles(), (std::vector<double>{1, 0}));
  EXPECT_THROW(NpyArray::from_f8({2, 2}, dv), teach::Error);  // 1 value for 4 slots
  const std::string bad_utf8[] = {"\xC3"};
  EXPECT_THROW(NpyArray::from_unicode({1}, bad_utf8), teach::Error);
  const std::string long_word[] = {"toolong"};
  EXPECT_THROW(NpyArray::from_bytes({1}, long_word, 3), teach::Error);
}

// ---- atomic writes ----

TEST(Npz, FailedWriteKeepsThePreviousFile) {
  TempDir dir;
  const fs::path p = dir / "keep.npz";
  const NpyMap good = sample_arrays();
  write_npz(p, good, false);
  NpyMap bad = good;
  bad["f8"].data.pop_back();  // no longer fills its shape
  EXPECT_THROW(write_npz(p, bad, true), teach::Error);
  expect_same(good, load_npz(p));
  // A write that fails after the archive is complete (its target is a directory, so the
  // final rename fails): the temp file goes, the directory stays as it was.
  fs::create_directories(dir / "taken" / "inside");
  EXPECT_THROW(write_npz(dir / "taken", good, true), teach::Error);
  EXPECT_TRUE(fs::is_directory(dir / "taken" / "inside"));
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir.path()))
    files += e.path().filename() == "keep.npz" || e.path().filename() == "taken" ? 1 : 100;
  EXPECT_EQ(files, 2);
}

TEST(Npz, WriteIntoMissingDirectoryFails) {
  TempDir dir;
  try {
    write_npz(dir / "no" / "such" / "x.npz", sample_arrays(), false);
    ADD_FAILURE();
  } catch (const teach::Error& e) {
    EXPECT_NE(std::string(e.what()).find("x.npz"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

// ---- malformed .npy images ----

TEST(NpyMalformed, TooShort) { expect_npy_error({0x93, 'N', 'U'}, "too short"); }

TEST(NpyMalformed, BadMagic) { expect_npy_error(std::vector<uint8_t>(64, 'x'), "bad magic"); }

TEST(NpyMalformed, UnknownVersion) {
  auto b = raw_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }", f8_payload(1));
  b[6] = 4;
  expect_npy_error(b, "unsupported .npy format version 4.0");
}

TEST(NpyMalformed, AbsurdHeaderLength) {
  std::vector<uint8_t> b = {0x93, 'N', 'U', 'M', 'P', 'Y', 2, 0, 0xFF, 0xFF, 0xFF, 0xFF, '{'};
  expect_npy_error(b, "absurd .npy header length");
}

TEST(NpyMalformed, TruncatedHeader) {
  auto b = raw_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }", "");
  b.resize(30);
  expect_npy_error(b, "truncated .npy header");
}

TEST(NpyMalformed, FortranOrder) {
  expect_npy_error(raw_npy("{'descr': '<f8', 'fortran_order': True, 'shape': (2, 2), }", f8_payload(4)),
                   "Fortran-order");
}

TEST(NpyMalformed, BigEndian) {
  expect_npy_error(raw_npy("{'descr': '>f8', 'fortran_order': False, 'shape': (1,), }", f8_payload(1)), "big-endian");
}

TEST(NpyMalformed, ObjectArray) {
  expect_npy_error(raw_npy("{'descr': '|O', 'fortran_order': False, 'shape': (1,), }", f8_payload(1)),
                   "object arrays (pickled Python objects)");
}

TEST(NpyMalformed, UnsupportedDtype) {
  expect_npy_error(raw_npy("{'descr': '<c16', 'fortran_order': False, 'shape': (1,), }", f8_payload(2)),
                   "unsupported dtype (dtype '<c16')");
}

TEST(NpyMalformed, StructuredDtype) {
  expect_npy_error(raw_npy("{'descr': [('a', '<f8')], 'fortran_order': False, 'shape': (1,), }", f8_payload(1)),
                   "structured");
}

TEST(NpyMalformed, AbsurdShapeIsNotAllocated) {
  expect_npy_error(raw_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000000,), }", f8_payload(1)),
                   "truncated data: shape (1000000000000,) of '<f8' needs 8000000000000 bytes");
}

TEST(NpyMalformed, ShapeOverflow) {
  expect_npy_error(
      raw_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (4611686018427387904, 4), }", f8_payload(1)),
      "absurd shape");
}

TEST(NpyMalformed, TruncatedData) {
  auto b = raw_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }", f8_payload(6));
  b.pop_back();
  expect_npy_error(b, "truncated data");
}

TEST(NpyMalformed, TrailingBytes) {
  expect_npy_error(raw_npy("{'descr': '<i4', 'fortran_order': False, 'shape': (2,), }", std::string(12, '\0')),
                   "4 unexpected bytes after the array data");
}

TEST(NpyMalformed, MissingHeaderKey) {
  expect_npy_error(raw_npy("{'descr': '<f8', 'shape': (1,), }", f8_payload(1)), "header lacks");
}

TEST(NpyMalformed, GarbledHeader) {
  expect_npy_error(raw_npy("{'descr': '<f8', 'fortran_order': Maybe, 'shape': (1,), }", f8_payload(1)),
                   "bad .npy header: expected True or False");
  expect_npy_error(raw_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (-1,), }", f8_payload(1)),
                   "non-negative integers");
}

TEST(NpyMalformed, InvalidUnicodeCodePoint) {
  std::string payload(4, '\0');
  const uint32_t cp = 0x110000;
  std::memcpy(payload.data(), &cp, 4);
  const NpyArray a = read_npy(raw_npy("{'descr': '<U1', 'fortran_order': False, 'shape': (), }", payload), "u.npy");
  EXPECT_THROW(a.to_strings(), teach::Error);
}

// ---- malformed .npz archives ----

TEST(NpzMalformed, NotAZip) {
  TempDir dir;
  teach::test::write_text(dir / "junk.npz", std::string(500, 'j'));
  expect_npz_error(dir / "junk.npz", "not a readable .npz (zip) archive");
}

TEST(NpzMalformed, MissingFile) {
  TempDir dir;
  expect_npz_error(dir / "absent.npz", "NumPy file " + (dir / "absent.npz").string() + ": cannot open (No such file");
}

TEST(NpzMalformed, TruncatedArchive) {
  TempDir dir;
  write_npz(dir / "t.npz", sample_arrays(), false);
  auto bytes = read_input(dir / "t.npz", InputKind::numpy);
  bytes.resize(bytes.size() / 2);
  write_bytes(dir / "t.npz", bytes);
  expect_npz_error(dir / "t.npz", "not a readable .npz");
}

TEST(NpzMalformed, CorruptStoredMemberFailsCrc) {
  TempDir dir;
  const std::vector<double> v(1000, 1.0);
  NpyMap m;
  m["v"] = NpyArray::from_f8({1000}, v);
  write_npz(dir / "c.npz", m, false);
  auto bytes = read_input(dir / "c.npz", InputKind::numpy);
  bytes[4000] ^= 0x55;  // inside the stored array data
  write_bytes(dir / "c.npz", bytes);
  expect_npz_error(dir / "c.npz", "corrupt zip member");
}

TEST(NpzMalformed, CorruptDeflateStream) {
  TempDir dir;
  std::vector<double> v(20000);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::sin(double(i) * 1.7) * 1e3;  // barely compressible
  NpyMap m;
  m["v"] = NpyArray::from_f8({20000}, v);
  write_npz(dir / "d.npz", m, true);
  auto bytes = read_input(dir / "d.npz", InputKind::numpy);
  for (std::size_t i = 2000; i < 2100; ++i) bytes[i] ^= 0xA5;
  write_bytes(dir / "d.npz", bytes);
  expect_npz_error(dir / "d.npz", "corrupt zip member");
}

TEST(NpzMalformed, MemberIsNotNpy) {
  TempDir dir;
  python_zip(dir / "n.npz", "readme.txt", {'h', 'i'});
  expect_npz_error(dir / "n.npz", "member 'readme.txt' is not an .npy array");
}

TEST(NpzMalformed, PickledObjectMember) {
  TempDir dir;
  teach::test::run_python(kNpzCheck, "pickle " + (dir / "p.npz").string());
  expect_npz_error(dir / "p.npz", "object arrays");
}

TEST(NpzMalformed, AbsurdShapeInMember) {
  TempDir dir;
  python_zip(dir / "big.npz", "x.npy",
             raw_npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000000,), }", f8_payload(2)));
  expect_npz_error(dir / "big.npz", "truncated data");
}

TEST(NpzMalformed, WrongDtypeForCaller) {
  TempDir dir;
  const std::string s[] = {"x"};
  NpyMap m;
  m["poses"] = NpyArray::from_unicode({1}, s);
  write_npz(dir / "w.npz", m, false);
  try {
    load_npz(dir / "w.npz").at("poses").to_doubles();
    ADD_FAILURE();
  } catch (const teach::Error& e) {
    EXPECT_NE(std::string(e.what()).find("w.npz:poses: expected numbers, got dtype '<U1'"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace teach::data
