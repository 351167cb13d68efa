// The shared small I/O pieces: the atomic writer, the text escapes, the base64 codec of the VTU
// files and the list of output names.
#include "pfem/common/text_escape.hpp"
#include "pfem/common/text_file.hpp"
#include "pfem/driver/run_driver.hpp"
#include "pfem/io/base64.hpp"
#include "pfem/io/output_fields.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

[[maybe_unused]] auto* const kCleanup = pfem::test::remove_scratch_at_exit("text_io");

fs::path scratch() { return pfem::test::scratch_dir("text_io"); }

std::string decode_all(const std::string& text) {
  const std::vector<unsigned char> b = pfem::base64_decode(text, 0, text.size(), "test");
  return std::string(b.begin(), b.end());
}

// ---------------------------------------------------------------- atomic writer

TEST(AtomicWrite, WritesTheTextAndLeavesNoTemporary) {
  const std::string path = (scratch() / "a.txt").string();
  pfem::write_text_atomic(path, "first\n");
  pfem::write_text_atomic(path, "second, longer\n");  // replaces the whole file
  std::string text;
  ASSERT_TRUE(pfem::try_read_text_file(path, text));
  EXPECT_EQ(text, "second, longer\n");
  EXPECT_FALSE(fs::exists(pfem::temporary_path(path)));
  EXPECT_EQ(pfem::temporary_path(path), path + ".tmp");
}

TEST(AtomicWrite, FailingBodyKeepsTheOldFile) {
  const std::string path = (scratch() / "keep.txt").string();
  pfem::write_text_atomic(path, "good");
  EXPECT_THROW(pfem::write_file_atomic(path,
                                       [](std::ostream& os) {
                                         os << "half of it";
                                         throw std::runtime_error("stop");
                                       }),
               std::runtime_error);
  EXPECT_EQ(pfem::read_text_file(path, "test file"), "good");
  EXPECT_FALSE(fs::exists(pfem::temporary_path(path)));
}

TEST(AtomicWrite, BinaryBytesUnchanged) {
  const std::string path = (scratch() / "bytes.bin").string();
  const std::string bytes("a\0b\r\n\xff", 6);
  pfem::write_file_atomic(path, [&](std::ostream& os) { os.write(bytes.data(), 6); });
  EXPECT_EQ(fs::file_size(path), 6u);
  EXPECT_EQ(pfem::read_text_file(path, "test file"), bytes);
}

TEST(AtomicWrite, UnwritableFolderThrows) {
  const std::string path = (scratch() / "no_such_folder" / "x.txt").string();
  EXPECT_THROW(pfem::write_text_atomic(path, "x"), std::runtime_error);
  EXPECT_FALSE(fs::exists(path));
}

TEST(ReadTextFile, MissingFile) {
  const std::string path = (scratch() / "missing.txt").string();
  std::string text = "unchanged";
  EXPECT_FALSE(pfem::try_read_text_file(path, text));
  EXPECT_EQ(text, "unchanged");
  EXPECT_EQ(pfem::test::input_error([&] { pfem::read_text_file(path, "VTU file"); }),
            path + ": cannot open VTU file");
}

// ---------------------------------------------------------------- escapes

TEST(TextEscape, CsvField) {
  EXPECT_EQ(pfem::csv_field("plain"), "plain");
  EXPECT_EQ(pfem::csv_field(""), "");
  EXPECT_EQ(pfem::csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(pfem::csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(pfem::csv_field(" padded"), "\" padded\"");
  EXPECT_EQ(pfem::csv_field("#comment"), "\"#comment\"");
  EXPECT_EQ(pfem::csv_field("two\nlines"), "\"two\nlines\"");
}

TEST(TextEscape, Markdown) {
  EXPECT_EQ(pfem::markdown_escape("a|b*c\nd"), "a\\|b\\*c d");
  EXPECT_EQ(pfem::markdown_escape("a|b*c\r", false), "a\\|b*c ");
}

TEST(TextEscape, XmlRoundTrip) {
  const std::string s = "a<b & \"c\" > 'd'";
  EXPECT_EQ(pfem::xml_escape(s), "a&lt;b &amp; &quot;c&quot; &gt; &apos;d&apos;");
  EXPECT_EQ(pfem::xml_unescape(pfem::xml_escape(s)), s);
  EXPECT_EQ(pfem::xml_unescape("&amp;lt;"), "&lt;");  // decoded once only
  EXPECT_EQ(pfem::xml_unescape("no entity & here"), "no entity & here");
}

// ---------------------------------------------------------------- base64

TEST(Base64, KnownVectors) {
  // RFC 4648 section 10.
  const char* plain[] = {"", "f", "fo", "foo", "foob", "fooba", "foobar"};
  const char* coded[] = {"", "Zg==", "Zm8=", "Zm9v", "Zm9vYg==", "Zm9vYmE=", "Zm9vYmFy"};
  for (int k = 0; k < 7; ++k) {
    EXPECT_EQ(pfem::base64_encode(plain[k], std::strlen(plain[k])), coded[k]) << plain[k];
    EXPECT_EQ(decode_all(coded[k]), plain[k]) << coded[k];
  }
}

TEST(Base64, StreamedChunksEqualOneBlock) {
  std::vector<unsigned char> data(1000);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<unsigned char>(i * 37 + 11);
  const std::string whole = pfem::base64_encode(data.data(), data.size());
  EXPECT_EQ(whole.size(), 4 * ((data.size() + 2) / 3));
  // Chunks of 1, 2, 3, ... bytes leave 0-2 bytes pending between calls.
  std::ostringstream os;
  pfem::Base64Encoder enc(os);
  for (std::size_t at = 0, len = 1; at < data.size(); at += len, ++len)
    enc.write(data.data() + at, std::min(len, data.size() - at));
  enc.finish();
  EXPECT_EQ(os.str(), whole);
  const std::vector<unsigned char> back = pfem::base64_decode(whole, 0, whole.size(), "test");
  EXPECT_EQ(back, data);
}

TEST(Base64, DoublesRoundTripBitForBit) {
  const double values[] = {0.0, -0.0, 1.0 / 3.0, -1e-300, 6.02214076e23, 4.9e-324};
  const std::string text = pfem::base64_encode(values, sizeof values);
  const std::vector<unsigned char> back = pfem::base64_decode(text, 0, text.size(), "test");
  ASSERT_EQ(back.size(), sizeof values);
  EXPECT_EQ(std::memcmp(back.data(), values, sizeof values), 0);
}

TEST(Base64, SeparatelyPaddedBlocksAndWhiteSpace) {
  // A VTU array: a padded 8-byte size header, then the padded data, with a line break between.
  const std::uint64_t n = 1;
  const std::string text = pfem::base64_encode(&n, 8) + "\n  " + pfem::base64_encode("f", 1);
  const std::vector<unsigned char> back = pfem::base64_decode(text, 0, text.size(), "test");
  ASSERT_EQ(back.size(), 9u);
  std::uint64_t m = 0;
  std::memcpy(&m, back.data(), 8);
  EXPECT_EQ(m, 1u);
  EXPECT_EQ(back[8], 'f');
}

TEST(Base64, RejectsBadInput) {
  const auto err = [](const std::string& s) {
    return pfem::test::input_error([&] { pfem::base64_decode(s, 0, s.size(), "arr"); });
  };
  EXPECT_EQ(err("Zm9*"), "arr: invalid base64 character");
  EXPECT_EQ(err("Zm9"), "arr: truncated base64 data");
  EXPECT_EQ(err("=m9v"), "arr: bad base64 padding");
}

// ---------------------------------------------------------------- output names

TEST(OutputFields, HistoryColumnsInWriterOrder) {
  const std::vector<std::string> c = pfem::history_column_names();
  ASSERT_EQ(c.size(), 20u);
  EXPECT_EQ(c.front(), "increment");
  EXPECT_EQ(c[1], "time");
  EXPECT_EQ(c.back(), "contact_overlaps");
  EXPECT_EQ(std::set<std::string>(c.begin(), c.end()).size(), c.size());  // no repeats
}

TEST(OutputFields, NodalQuantitySubsets) {
  const std::vector<std::string> probes = pfem::probe_quantities();
  const std::vector<std::string> vtu = pfem::vtu_scalar_fields();
  const std::vector<std::string> png = pfem::png_fields();
  EXPECT_EQ(probes.size(), 13u);
  EXPECT_EQ(vtu.size(), 8u);
  EXPECT_EQ(png.size(), 19u);
  EXPECT_EQ(png.back(), "group");
  // Every probe quantity and VTU field can also colour a PNG.
  for (const auto& q : probes) EXPECT_NE(std::find(png.begin(), png.end(), q), png.end()) << q;
  for (const auto& q : vtu) EXPECT_NE(std::find(png.begin(), png.end(), q), png.end()) << q;
  EXPECT_EQ(pfem::group_in_region_column("layer1", "die"), "layer1_in_die");
  EXPECT_EQ(pfem::others_in_region_column("die"), "others_in_die");
}

// The driver writes what the lists name: a two-increment run of a block under gravity.
TEST(OutputFields, DriverWritesTheListedNames) {
  const pfem::CaseConfig c = pfem::parse_case(nlohmann::json::parse(R"({
    "time": {"scheme": "quasi_static", "dt": 0.5, "end_time": 1.0},
    "gravity": [0, -9810],
    "materials": {"steel": {"E": 2e5, "nu": 0.3, "density": 7.85}},
    "bodies": [{"name": "block", "material": "steel",
                "geometry": {"rectangle": [0, 0, 4, 2], "spacing": 1}}],
    "boundary_conditions": [{"select": {"segment": [0, 0, 4, 0]}, "type": "fixed"}],
    "output": {"progress": false}
  })"));
  pfem::RunOptions o;
  o.out_dir = (scratch() / "run").string();
  o.progress = false;
  o.quiet = true;
  int served = 0;
  const pfem::RunResult r =
      pfem::run_simulation(c, o, [&](const pfem::Simulation& sim, const pfem::StepReport&) {
        std::vector<double> v;
        for (const pfem::NodalQuantity& q : pfem::kNodalQuantities)
          served += pfem::nodal_scalar_field(sim, q.name, v) && v.size() == 15;
      });
  ASSERT_TRUE(r.completed) << r.message;
  EXPECT_EQ(served, 2 * int(std::size(pfem::kNodalQuantities)));
  // history.csv starts with the listed columns; the rest are the support's reactions.
  std::istringstream history(pfem::read_text_file(o.out_dir + "/history.csv", "history"));
  std::string header;
  std::getline(history, header);
  std::string listed;
  for (const std::string& name : pfem::history_column_names()) listed += name + ",";
  EXPECT_EQ(header, listed + "bc0_fx,bc0_fy");
  const auto summary =
      nlohmann::json::parse(pfem::read_text_file(o.out_dir + "/summary.json", "summary"));
  for (const pfem::OutputName& k : pfem::kSummaryRunKeys)
    EXPECT_TRUE(summary.contains(k.name)) << k.name;
}

}  // namespace
