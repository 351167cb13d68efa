// Tests of the curve plots (PNG read back with cairo) and of the CSV reader that feeds them.
#include "pfem/io/curve_plot.hpp"

#include <cairo.h>
#include <gtest/gtest.h>

#include "test_support.hpp"
#ifdef PFEM_HAVE_PLPLOT
#include <plplot.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace pfem;

namespace {

fs::path scratch_dir() { return pfem::test::scratch_dir("plot"); }

[[maybe_unused]] ::testing::Environment* const kCleanup = pfem::test::remove_scratch_at_exit("plot");

fs::path write_text(const std::string& name, const std::string& text) {
  const fs::path p = scratch_dir() / name;
  std::ofstream os(p, std::ios::binary);
  os << text;
  return p;
}

bool has_png_signature(const fs::path& p) {
  std::ifstream is(p, std::ios::binary);
  char sig[8] = {};
  return is.read(sig, 8) && std::memcmp(sig, "\x89PNG\r\n\x1a\n", 8) == 0;
}

struct PngInfo {
  int width = 0, height = 0;
  std::size_t distinct_colours = 0;  // rough measure that something was drawn
};

PngInfo read_png(const fs::path& p) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(p.c_str());
  PngInfo info;
  if (cairo_surface_status(s) == CAIRO_STATUS_SUCCESS) {
    info.width = cairo_image_surface_get_width(s);
    info.height = cairo_image_surface_get_height(s);
    cairo_surface_flush(s);
    const unsigned char* data = cairo_image_surface_get_data(s);
    const int stride = cairo_image_surface_get_stride(s);
    std::vector<uint32_t> seen;
    for (int y = 0; y < info.height; y += 3)
      for (int x = 0; x < info.width; x += 3) {
        uint32_t px;
        std::memcpy(&px, data + y * stride + 4 * x, 4);
        if (std::find(seen.begin(), seen.end(), px) == seen.end() && seen.size() < 1000)
          seen.push_back(px);
      }
    info.distinct_colours = seen.size();
  }
  cairo_surface_destroy(s);
  return info;
}

PlotSpec two_curves() {
  PlotSpec spec;
  spec.title = "two curves";
  spec.xlabel = "x [mm]";
  spec.ylabel = "y [-]";
  Curve a, b;
  a.label = "sine";
  b.label = "cosine";
  b.style = "points";
  for (int i = 0; i <= 40; ++i) {
    const double x = 0.1 * i;
    a.x.push_back(x);
    a.y.push_back(std::sin(x));
    b.x.push_back(x);
    b.y.push_back(std::cos(x));
  }
  spec.curves = {a, b};
  return spec;
}

#ifdef PFEM_HAVE_PLPLOT
constexpr bool kHavePlplot = true;
#else
constexpr bool kHavePlplot = false;
#endif

}  // namespace

TEST(CurvePlot, WritesPngOfRequestedSize) {
  if (!kHavePlplot) GTEST_SKIP() << "built without PLplot";
  const fs::path out = scratch_dir() / "two.png";
  PlotSpec spec = two_curves();
  spec.width = 640;
  spec.height = 480;
  write_curve_png(out.string(), spec);
  ASSERT_TRUE(fs::exists(out));
  EXPECT_TRUE(has_png_signature(out));
  const PngInfo info = read_png(out);
  EXPECT_EQ(info.width, 640);
  EXPECT_EQ(info.height, 480);
  EXPECT_GT(info.distinct_colours, 10u);  // white, black, grid, two curve colours, anti-aliasing
}

TEST(CurvePlot, DefaultSizeAndLineAndPoints) {
  if (!kHavePlplot) GTEST_SKIP() << "built without PLplot";
  const fs::path out = scratch_dir() / "default.png";
  PlotSpec spec = two_curves();
  spec.curves[0].style = "line+points";
  spec.curves[1].colour = 7;
  write_curve_png(out.string(), spec);
  const PngInfo info = read_png(out);
  EXPECT_EQ(info.width, 900);
  EXPECT_EQ(info.height, 650);
}

TEST(CurvePlot, LogAxes) {
  if (!kHavePlplot) GTEST_SKIP() << "built without PLplot";
  PlotSpec spec;
  spec.xlabel = "h [mm]";
  spec.ylabel = "error";
  spec.logx = spec.logy = true;
  Curve c;
  c.label = "error ~ h";
  c.style = "line+points";
  c.x = {0.125, 0.25, 0.5, 1.0};
  c.y = {1.2e-4, 4.6e-4, 1.9e-3, 7.5e-3};
  Curve ref;
  ref.label = "slope 2";
  ref.x = {0.125, 1.0};
  ref.y = {1.2e-4, 1.2e-4 * 64};
  spec.curves = {c, ref};
  const fs::path out = scratch_dir() / "log.png";
  write_curve_png(out.string(), spec);
  EXPECT_TRUE(has_png_signature(out));
  EXPECT_EQ(read_png(out).width, 900);

  // A narrow log range (less than a decade) and only one log axis.
  spec.logx = false;
  spec.curves[0].y = {5.8e-3, 6.5e-3, 7.9e-3, 9.1e-3};
  spec.curves.resize(1);
  write_curve_png(out.string(), spec);
  EXPECT_TRUE(has_png_signature(out));

  // Non-positive data cannot be shown on a log axis.
  spec.curves[0].y[1] = 0;
  EXPECT_THROW(write_curve_png(out.string(), spec), std::runtime_error);
}

TEST(CurvePlot, RangeAndSinglePoint) {
  if (!kHavePlplot) GTEST_SKIP() << "built without PLplot";
  PlotSpec spec;
  Curve c;
  c.label = "one point";
  c.x = {2};
  c.y = {3};
  spec.curves = {c};
  const fs::path out = scratch_dir() / "one.png";
  write_curve_png(out.string(), spec);  // degenerate limits are widened
  EXPECT_TRUE(has_png_signature(out));
  const double nan = std::nan("");
  spec.range = std::array<double, 4>{0, 10, nan, nan};
  write_curve_png(out.string(), spec);
  EXPECT_TRUE(has_png_signature(out));
  spec.range = std::array<double, 4>{5, 1, nan, nan};
  EXPECT_THROW(write_curve_png(out.string(), spec), std::runtime_error);
}

TEST(CurvePlot, RejectsBadSpecs) {
  const std::string out = (scratch_dir() / "bad.png").string();
  PlotSpec spec = two_curves();
  spec.curves[1].x.clear();
  spec.curves[1].y.clear();
  try {
    write_curve_png(out, spec);
    FAIL() << "empty curve accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cosine"), std::string::npos) << e.what();
  }
  spec = two_curves();
  spec.curves[0].y.pop_back();
  EXPECT_THROW(write_curve_png(out, spec), std::runtime_error);
  spec = two_curves();
  spec.curves[0].style = "dashed";
  EXPECT_THROW(write_curve_png(out, spec), std::runtime_error);
  spec = two_curves();
  spec.curves[0].y[3] = std::nan("");
  EXPECT_THROW(write_curve_png(out, spec), std::runtime_error);
  spec = two_curves();
  spec.curves.clear();
  EXPECT_THROW(write_curve_png(out, spec), std::runtime_error);
  EXPECT_THROW(write_curve_png((scratch_dir() / "no_such_dir" / "x.png").string(), two_curves()),
               std::runtime_error);
}

TEST(CurvePlot, CrowdedPlotLargeValuesAndManyCurves) {
  if (!kHavePlplot) GTEST_SKIP() << "built without PLplot";
  // Curves filling the whole box push the legend below the plot; values of order 1e6 are
  // labelled with a common power of ten.
  PlotSpec spec;
  spec.title = "crowded";
  for (int k = 0; k < 12; ++k) {
    Curve c;
    c.label = "curve " + std::to_string(k);
    c.style = k % 3 == 0 ? "line" : k % 3 == 1 ? "points" : "line+points";
    for (int i = 0; i <= 60; ++i) {
      c.x.push_back(i);
      c.y.push_back(1e6 * std::sin(0.2 * i + 0.5 * k));
    }
    spec.curves.push_back(c);
  }
  const fs::path out = scratch_dir() / "crowded.png";
  write_curve_png(out.string(), spec);
  const PngInfo info = read_png(out);
  EXPECT_EQ(info.width, 900);
  EXPECT_EQ(info.height, 650);
}

TEST(CurvePlot, RepeatedCallsLeaveNoState) {
  if (!kHavePlplot) GTEST_SKIP() << "built without PLplot";
#ifdef PFEM_HAVE_PLPLOT
  PLINT stream_before = -1, stream_after = -2;
  plgstrm(&stream_before);
#endif
  for (int i = 0; i < 5; ++i) {
    PlotSpec spec = two_curves();
    spec.width = 300 + 100 * i;
    spec.height = 200 + 50 * i;
    const fs::path out = scratch_dir() / ("repeat" + std::to_string(i) + ".png");
    write_curve_png(out.string(), spec);
    const PngInfo info = read_png(out);
    EXPECT_EQ(info.width, spec.width);
    EXPECT_EQ(info.height, spec.height);
  }
#ifdef PFEM_HAVE_PLPLOT
  plgstrm(&stream_after);
  EXPECT_EQ(stream_before, stream_after);  // the caller's current stream is restored
#endif
}

TEST(CurvePlot, ConcurrentCallsAreSafe) {
  if (!kHavePlplot) GTEST_SKIP() << "built without PLplot";
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([t] {
      PlotSpec spec = two_curves();
      spec.width = 400 + 10 * t;
      write_curve_png((scratch_dir() / ("thread" + std::to_string(t) + ".png")).string(), spec);
    });
  for (auto& th : threads) th.join();
  for (int t = 0; t < 4; ++t)
    EXPECT_EQ(read_png(scratch_dir() / ("thread" + std::to_string(t) + ".png")).width, 400 + 10 * t);
}

TEST(CsvTable, ReadsQuotedFieldsAndSkipsComments) {
  const fs::path p = write_text("quoted.csv",
                                "# produced by a test\r\n"
                                "\"time, s\",\"force \"\"F\"\" [N]\",note\r\n"
                                "0, 1.5 ,\"a, b\"\r\n"
                                "\n"
                                "1,+2.5e1,\"two\nlines\"\n"
                                "2,,\n");
  const CsvTable t = read_csv_table(p.string());
  ASSERT_EQ(t.columns.size(), 3u);
  EXPECT_EQ(t.columns[0], "time, s");
  EXPECT_EQ(t.columns[1], "force \"F\" [N]");
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_EQ(t.rows[0][2], "a, b");
  EXPECT_EQ(t.rows[1][2], "two\nlines");
  EXPECT_EQ(t.line_of_row[0], 3);
  EXPECT_EQ(t.line_of_row[1], 5);
  EXPECT_EQ(t.line_of_row[2], 7);

  const Curve c = curve_from_csv(t, "time, s", "force \"F\" [N]");
  ASSERT_EQ(c.x.size(), 2u);  // the row with an empty force cell is skipped
  EXPECT_DOUBLE_EQ(c.y[0], 1.5);
  EXPECT_DOUBLE_EQ(c.y[1], 25.0);
  EXPECT_EQ(c.label, "quoted.csv:force \"F\" [N]");
}

TEST(CsvTable, MissingColumnNamesFileAndColumns) {
  const fs::path p = write_text("cols.csv", "r,ur\n1,2\n");
  const CsvTable t = read_csv_table(p.string());
  try {
    curve_from_csv(t, "r", "ur_lame");
    FAIL() << "missing column accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cols.csv"), std::string::npos) << msg;
    EXPECT_NE(msg.find("'ur_lame'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("columns: r, ur"), std::string::npos) << msg;
  }
}

TEST(CsvTable, NonNumericCellNamesFileLineAndColumn) {
  const fs::path p = write_text("bad.csv", "x,y\n1,2\n2,abc\n");
  const CsvTable t = read_csv_table(p.string());
  try {
    curve_from_csv(t, "x", "y");
    FAIL() << "non-numeric cell accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.csv:3"), std::string::npos) << msg;
    EXPECT_NE(msg.find("column 'y'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("'abc'"), std::string::npos) << msg;
  }
}

TEST(CsvTable, MalformedFiles) {
  EXPECT_THROW(read_csv_table((scratch_dir() / "does_not_exist.csv").string()), InputError);
  EXPECT_THROW(read_csv_table(write_text("empty.csv", "\n# nothing\n").string()), InputError);
  EXPECT_THROW(read_csv_table(write_text("ragged.csv", "a,b\n1,2,3\n").string()), InputError);
  EXPECT_THROW(read_csv_table(write_text("open.csv", "a,b\n1,\"2\n").string()), InputError);
  EXPECT_THROW(read_csv_table(write_text("dup.csv", "a,a\n1,2\n").string()), InputError);
  try {
    read_csv_table(write_text("ragged2.csv", "a,b\n1,2\n3\n").string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ragged2.csv:3"), std::string::npos) << e.what();
  }
}

// An absent label gives "file:column"; an explicit one is kept, even when it is empty, and an
// empty label keeps the curve out of the legend.
TEST(CsvTable, CurveLabelDefaultsOnlyWhenAbsent) {
  const fs::path p = write_text("labels.csv", "t,a#b\n0,1\n1,2\n");
  const CsvTable t = read_csv_table(p.string());
  EXPECT_EQ(curve_from_csv(t, "t", "a#b").label, "labels.csv:a##b");  // '#' escaped for PLplot
  EXPECT_EQ(curve_from_csv(t, "t", "a#b", std::nullopt).label, "labels.csv:a##b");
  EXPECT_EQ(curve_from_csv(t, "t", "a#b", std::string()).label, "");
  EXPECT_EQ(curve_from_csv(t, "t", "a#b", std::string("mine")).label, "mine");

  PlotSpec spec;
  spec.curves = {curve_from_csv(t, "t", "a#b", std::string()), curve_from_csv(t, "t", "a#b"),
                 curve_from_csv(t, "t", "a#b", std::string())};
  EXPECT_EQ(legend_entries(spec), std::vector<std::size_t>{1});
}

// docs/plotting.md, spec mode: `"label": ""` leaves the curve out of the legend, a curve without
// "label" is listed as "file:y".
TEST(PlotSpecFile, EmptyLabelIsUnlistedAndMissingLabelDefaults) {
  write_text("spec_data.csv", "time,ke,se\n0,0,0\n1,1,2\n2,4,3\n");
  const fs::path spec_path = write_text("labels_spec.json", R"({
    "file": "spec_data.csv", "x": "time",
    "curves": [
      {"y": "ke", "label": ""},
      {"y": "se"},
      {"y": "se", "label": "strain"}
    ]})");
  const PlotSpec spec = read_plot_spec(spec_path.string());
  ASSERT_EQ(spec.curves.size(), 3u);
  EXPECT_EQ(spec.curves[0].label, "");
  EXPECT_EQ(spec.curves[1].label, "spec_data.csv:se");
  EXPECT_EQ(spec.curves[2].label, "strain");
  EXPECT_EQ(legend_entries(spec), (std::vector<std::size_t>{1, 2}));
  EXPECT_EQ(spec.curves[0].y, (std::vector<double>{0, 1, 4}));  // the unlisted curve is still drawn

  if (kHavePlplot) {
    const fs::path out = scratch_dir() / "labels_spec.png";
    write_curve_png(out.string(), spec);
    EXPECT_TRUE(has_png_signature(out));
  }
}

TEST(PlotSpecFile, ErrorsNameSpecFileAndKey) {
  write_text("spec_err.csv", "x,y\n0,1\n");
  const fs::path bad_label = write_text("bad_label.json",
                                        R"({"file": "spec_err.csv", "x": "x", "curves": [{"y": "y", "label": 3}]})");
  try {
    read_plot_spec(bad_label.string());
    FAIL() << "numeric label accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad_label.json"), std::string::npos) << msg;
    EXPECT_NE(msg.find("curves[0].label"), std::string::npos) << msg;
  }
  const fs::path bad_column = write_text("bad_column.json",
                                         R"({"file": "spec_err.csv", "x": "x", "curves": [{"y": "z"}]})");
  try {
    read_plot_spec(bad_column.string());
    FAIL() << "missing column accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("curves[0]"), std::string::npos) << msg;
    EXPECT_NE(msg.find("'z'"), std::string::npos) << msg;
  }
}
