// OUT.xdmf beside every output (issue 26): one grid per snapshot in each
// of the three temporal collections, every HDF5 reference naming a dataset
// of the output, contact segments between the nearest Lees-Edwards images,
// `granheat xdmf` rewriting the same text (adding the segments to an output
// without them), and a valid file after a SIGKILL. The readers' own view
// (meshio, ParaView) is tests/check_xdmf_meshio.py and scripts/check_paraview.sh.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <limits>
#include <regex>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "granheat/core/error.hpp"
#include "granheat/io/hdf5_file.hpp"
#include "granheat/io/xdmf_writer.hpp"

namespace granheat {
namespace {

namespace fs = std::filesystem;
using namespace cli_test;

fs::path scratch_dir(const std::string& name) { return fresh_scratch_dir("xdmf", name); }

std::vector<std::string> run_args(const fs::path& dir, const std::string& strain) {
  return {GRANHEAT_BINARY,
          "run",
          kDefaultConfig,
          "-o",
          (dir / "run.h5").string(),
          "--set",
          "grains.count=120",
          "--set",
          "loading.strain=" + strain,
          "--set",
          "output.every_strain=0.02",
          "--set",
          "output.snapshot_every_strain=0.1",
          "--set",
          "preparation.relax_time=50"};
}

long count(const std::string& text, const std::string& part) {
  long n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

// The XDMF is complete XML of three collections with one grid per snapshot
// each, and every dataset it references exists in the output.
void expect_consistent(const fs::path& xdmf, const io::Hdf5File& h5, long snapshots) {
  const std::string text = read_text(xdmf);
  EXPECT_EQ(text.rfind("<?xml", 0), 0u);
  EXPECT_NE(text.find("<Xdmf Version=\"3.0\">"), std::string::npos);
  EXPECT_EQ(text.substr(text.size() - 8), "</Xdmf>\n");
  EXPECT_EQ(count(text, "CollectionType=\"Temporal\""), 3);
  for (const char* grid : {"grains", "contacts", "cell"})
    EXPECT_EQ(count(text, std::string("<Grid Name=\"") + grid + "\" GridType=\"Uniform\">"), snapshots) << grid;
  EXPECT_EQ(count(text, "<Grid"), count(text, "</Grid>"));
  EXPECT_EQ(count(text, "<DataItem"), count(text, "</DataItem>"));
  const std::regex reference(">" + h5.path().substr(h5.path().rfind('/') + 1) + ":(/[^<]+)<");
  long references = 0;
  for (std::sregex_iterator it(text.begin(), text.end(), reference), end; it != end; ++it, ++references)
    EXPECT_TRUE(h5.exists((*it)[1].str())) << (*it)[1].str();
  EXPECT_GE(references, 10 * snapshots);
}

TEST(Xdmf, WrittenBesideTheOutputWithEverySnapshot) {
  const fs::path dir = scratch_dir("run");
  const Result r = run(run_args(dir, "0.3"), dir / "run.log");
  ASSERT_EQ(r.code, 0) << r.output;
  const io::Hdf5File h5 = io::Hdf5File::open_read((dir / "run.h5").string());
  const auto snapshots = static_cast<long>(h5.list_children("/snapshots").size());
  EXPECT_GE(snapshots, 3);
  ASSERT_TRUE(fs::exists(dir / "run.xdmf"));
  EXPECT_FALSE(fs::exists(dir / "run.xdmf.tmp"));
  expect_consistent(dir / "run.xdmf", h5, snapshots);
  const std::string text = read_text(dir / "run.xdmf");
  for (const char* name :
       {"\"id\"", "\"diameter\"", "\"velocity\"", "\"angular_velocity\"", "\"temperature\"", "\"normal_force\"",
        "\"tangential_force\"", "\"contact_radius\"", "\"sigma\"", "\"k_direct\""})
    EXPECT_EQ(count(text, "<Attribute Name=" + std::string(name)), snapshots) << name;

  // The incremental text is the text rebuilt from the file.
  io::XdmfWriter rebuilt((dir / "run.h5").string());
  rebuilt.rebuild(h5);
  EXPECT_EQ(rebuilt.text(), text);
  rebuilt.write();
  EXPECT_EQ(rebuilt.rewrites(), 1);
  EXPECT_EQ(rebuilt.bytes_written(), fs::file_size(dir / "run.xdmf"));
}

// The second end of each segment is the image of grain j nearest to grain i
// over all Lees-Edwards images (checked by brute force), so no segment
// crosses the box; some contacts do cross a boundary.
TEST(Xdmf, ContactSegmentsJoinTheNearestImages) {
  const fs::path dir = scratch_dir("segments");
  ASSERT_EQ(run(run_args(dir, "0.3"), dir / "run.log").code, 0);
  const io::Hdf5File h5 = io::Hdf5File::open_read((dir / "run.h5").string());
  long across = 0, contacts = 0;
  for (const std::string& name : h5.list_children("/snapshots")) {
    const std::string g = "/snapshots/" + name;
    const std::vector<double> x = h5.read_double(g + "/positions"), ends = h5.read_double(g + "/contact_segments");
    const std::vector<std::int64_t> pairs = h5.read_int(g + "/contacts/pairs");
    const std::vector<std::int64_t> nodes = h5.read_int(g + "/contact_segment_nodes");
    const double lx = h5.read_attribute_double(g, "Lx"), ly = h5.read_attribute_double(g, "Ly"),
                 lz = h5.read_attribute_double(g, "Lz"), s = h5.read_attribute_double(g, "shear_offset");
    const std::size_t m = pairs.size() / 2;
    ASSERT_EQ(ends.size(), 6 * m);
    ASSERT_EQ(nodes.size(), 2 * m);
    for (std::size_t k = 0; k < m; ++k) {
      EXPECT_EQ(nodes[2 * k], static_cast<std::int64_t>(2 * k));
      EXPECT_EQ(nodes[2 * k + 1], static_cast<std::int64_t>(2 * k + 1));
      const double* xi = &x[3 * static_cast<std::size_t>(pairs[2 * k])];
      const double* xj = &x[3 * static_cast<std::size_t>(pairs[2 * k + 1])];
      for (int c = 0; c < 3; ++c) EXPECT_EQ(ends[6 * k + c], xi[c]);
      double best = std::numeric_limits<double>::infinity();
      double nearest[3] = {0, 0, 0};
      for (int ky = -1; ky <= 1; ++ky)
        for (int kx = -2; kx <= 2; ++kx)
          for (int kz = -1; kz <= 1; ++kz) {
            const double image[3] = {xj[0] + ky * s + kx * lx, xj[1] + ky * ly, xj[2] + kz * lz};
            const double d2 =
                std::pow(image[0] - xi[0], 2) + std::pow(image[1] - xi[1], 2) + std::pow(image[2] - xi[2], 2);
            if (d2 < best) {
              best = d2;
              for (int c = 0; c < 3; ++c) nearest[c] = image[c];
            }
          }
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(ends[6 * k + 3 + c], nearest[c], 1e-9 * lx) << g << " contact " << k;
      EXPECT_LT(std::sqrt(best), 0.5 * std::min({lx, ly, lz}));
      if (std::abs(nearest[0] - xj[0]) + std::abs(nearest[1] - xj[1]) + std::abs(nearest[2] - xj[2]) > 1e-12) ++across;
      ++contacts;
    }
  }
  EXPECT_GT(contacts, 100);
  EXPECT_GT(across, 0);
}

TEST(Xdmf, SubcommandRewritesItAndAddsMissingSegments) {
  const fs::path dir = scratch_dir("subcommand");
  ASSERT_EQ(run(run_args(dir, "0.2"), dir / "run.log").code, 0);
  const std::string written = read_text(dir / "run.xdmf");
  std::vector<double> segments;
  {
    // An output written before the segments were part of the schema.
    io::Hdf5File h5 = io::Hdf5File::open_readwrite((dir / "run.h5").string());
    segments = h5.read_double("/snapshots/000001/contact_segments");
    for (const std::string& name : h5.list_children("/snapshots")) {
      h5.remove("/snapshots/" + name + "/contact_segments");
      h5.remove("/snapshots/" + name + "/contact_segment_nodes");
    }
  }
  fs::remove(dir / "run.xdmf");
  const Result r = run({GRANHEAT_BINARY, "xdmf", (dir / "run.h5").string()}, dir / "xdmf.log");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output, (dir / "run.xdmf").string() + "\n");
  EXPECT_EQ(read_text(dir / "run.xdmf"), written);
  const io::Hdf5File h5 = io::Hdf5File::open_read((dir / "run.h5").string());
  EXPECT_EQ(h5.read_double("/snapshots/000001/contact_segments"), segments);
}

TEST(Xdmf, ValidAfterSigkill) {
  const fs::path dir = scratch_dir("killed");
  const pid_t pid = start(run_args(dir, "20"), dir / "run.log");
  const fs::path xdmf = dir / "run.xdmf";
  const bool snapshots = wait_until(
      [&] { return fs::exists(xdmf) && count(read_text(xdmf), "<Grid Name=\"grains\" GridType=\"Uniform\">") >= 3; },
      60);
  ::kill(pid, SIGKILL);
  EXPECT_EQ(wait_exit_code(pid), 128 + SIGKILL);
  ASSERT_TRUE(snapshots) << read_text(dir / "run.log");
  const io::Hdf5File h5 = io::Hdf5File::open_read((dir / "run.h5").string());
  const std::string text = read_text(xdmf);
  const long grids = count(text, "<Grid Name=\"grains\" GridType=\"Uniform\">");
  // The XDMF names only flushed snapshots: the file may hold one more.
  const auto stored = static_cast<long>(h5.list_children("/snapshots").size());
  EXPECT_TRUE(grids == stored || grids + 1 == stored) << grids << " grids, " << stored << " snapshots";
  expect_consistent(xdmf, h5, grids);
}

TEST(Xdmf, PathAndSegmentEnds) {
  EXPECT_EQ(io::xdmf_path_for("a/b/run.h5"), "a/b/run.xdmf");
  EXPECT_EQ(io::xdmf_path_for("run.hdf5"), "run.hdf5.xdmf");
  const std::vector<double> x = {0, 0, 0, 9.5, 1, 0};
  const std::vector<std::int64_t> pairs = {0, 1};
  const std::vector<double> branch = {-0.5, 1, 0};  // across the x boundary of a box of length 10
  EXPECT_EQ(io::contact_segment_ends(x, pairs, branch), (std::vector<double>{0, 0, 0, -0.5, 1, 0}));
  const std::vector<std::int64_t> outside = {0, 2};
  EXPECT_THROW((void)io::contact_segment_ends(x, outside, branch), IoError);
}

}  // namespace
}  // namespace granheat
