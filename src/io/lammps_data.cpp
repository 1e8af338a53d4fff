// LAMMPS data file reader / writer for sphere packings (lammps_data.hpp).
#include "granheat/io/lammps_data.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <string_view>
#include <system_error>

#include "granheat/core/error.hpp"
#include "granheat/io/atomic_file.hpp"

namespace granheat {

namespace {

// ------------------------------------------------------------ tokenising

struct Line {
  std::string_view content;  // text before '#', trimmed
  std::string_view comment;  // text after '#', trimmed
  std::vector<std::string_view> tokens;
};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

Line split_line(std::string_view raw) {
  Line line;
  const std::size_t hash = raw.find('#');
  line.content = trim(raw.substr(0, hash));
  if (hash != std::string_view::npos) line.comment = trim(raw.substr(hash + 1));
  std::string_view rest = line.content;
  while (!rest.empty()) {
    std::size_t k = 0;
    while (k < rest.size() && !is_space(rest[k])) ++k;
    line.tokens.push_back(rest.substr(0, k));
    rest.remove_prefix(k);
    rest = trim(rest);
  }
  return line;
}

bool starts_with_letter(std::string_view tok) {
  if (tok.empty()) return false;
  const char c = tok.front();
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z');
}

// A section keyword starts with a letter; header and data lines with a number.
bool is_keyword_line(const Line& line) { return !line.tokens.empty() && starts_with_letter(line.tokens.front()); }

std::string shorten(std::string_view s) {
  constexpr std::size_t kMax = 80;
  if (s.size() <= kMax) return std::string(s);
  return std::string(s.substr(0, kMax)) + "...";
}

// ------------------------------------------------------------- the parser

class Parser {
 public:
  Parser(std::istream& in, std::string source, const LammpsDataOptions& options)
      : in_(in), source_(std::move(source)), options_(options) {}

  LammpsData parse();

 private:
  struct AtomRow {
    std::int64_t id;
    int type;
    Real diameter, density;
    Vec3 x;
    long line;
  };
  struct VelocityRow {
    std::int64_t id;
    Vec3 v, w;
    long line;
  };

  [[noreturn]] void fail(long line, const std::string& what) const {
    throw IoError(source_ + ":" + std::to_string(line) + ": " + what);
  }
  [[noreturn]] void fail(const std::string& what) const { fail(line_no_, what); }

  // Next raw line; false at end of file. Refuses NUL bytes and absurdly long
  // lines (binary files given by mistake).
  bool next_raw(std::string& raw) {
    if (!std::getline(in_, raw)) {
      if (in_.bad()) fail("read error");
      return false;
    }
    ++line_no_;
    if (raw.size() > 100000) fail("line longer than 100000 characters: not a LAMMPS data file?");
    if (raw.find('\0') != std::string::npos) fail("NUL byte in line: not a text LAMMPS data file?");
    return true;
  }

  // Next non-blank line (after stripping comments); nullopt at end of file.
  std::optional<Line> next_line() {
    while (next_raw(raw_)) {
      Line line = split_line(raw_);
      if (!line.tokens.empty()) return line;
    }
    return std::nullopt;
  }

  std::int64_t to_integer(std::string_view tok, const char* what) const {
    std::int64_t v = 0;
    const char* first = tok.data();
    const char* last = tok.data() + tok.size();
    if (first != last && *first == '+') ++first;
    const auto [ptr, ec] = std::from_chars(first, last, v);
    if (ec == std::errc::result_out_of_range) fail(std::string(what) + " '" + shorten(tok) + "' is out of range");
    if (ec != std::errc() || ptr != last)
      fail(std::string("expected an integer ") + what + ", got '" + shorten(tok) + "'");
    return v;
  }

  Real to_real(std::string_view tok, const char* what) const {
    double v = 0;
    const char* first = tok.data();
    const char* last = tok.data() + tok.size();
    if (first != last && *first == '+') ++first;
    const auto [ptr, ec] = std::from_chars(first, last, v);
    if (ec != std::errc() || ptr != last)
      fail(std::string("expected a number for ") + what + ", got '" + shorten(tok) + "'");
    if (!std::isfinite(v)) fail(std::string(what) + " must be finite, got '" + shorten(tok) + "'");
    return v;
  }

  void parse_header_line(const Line& line);
  // Reads the `count` data lines of `section`; calls row(line) for each.
  template <class Row>
  void read_section(const std::string& section, std::int64_t count, Row&& row);
  void read_atoms(const Line& keyword);
  void read_velocities();
  LammpsData finish();

  std::istream& in_;
  std::string source_;
  LammpsDataOptions options_;
  std::string raw_;
  long line_no_ = 0;

  std::string title_;
  std::optional<std::int64_t> atoms_, atom_types_;
  std::optional<std::array<Real, 2>> bounds_[3];
  std::optional<std::array<Real, 3>> tilt_;
  std::string atom_style_;
  std::vector<AtomRow> atoms_rows_;
  std::vector<VelocityRow> velocity_rows_;
  bool seen_atoms_ = false, seen_velocities_ = false, seen_masses_ = false, seen_pair_ = false, seen_pair_ij_ = false;
  // The keyword line that ended the previous section (lookahead).
  std::optional<Line> pending_;
  std::string pending_raw_;
};

void Parser::parse_header_line(const Line& line) {
  const auto& t = line.tokens;
  // Count of the leading numeric tokens.
  std::size_t numbers = 0;
  while (numbers < t.size() && !starts_with_letter(t[numbers])) ++numbers;
  std::string keyword;
  for (std::size_t k = numbers; k < t.size(); ++k) {
    if (!keyword.empty()) keyword += ' ';
    keyword += t[k];
  }
  static const char* axis_keys[3] = {"xlo xhi", "ylo yhi", "zlo zhi"};
  for (int a = 0; a < 3; ++a) {
    if (keyword != axis_keys[a]) continue;
    if (numbers != 2) fail("expected two numbers before '" + keyword + "', got " + std::to_string(numbers));
    if (bounds_[a]) fail("'" + keyword + "' given twice");
    const Real lo = to_real(t[0], axis_keys[a]), hi = to_real(t[1], axis_keys[a]);
    if (!(hi > lo))
      fail(std::string("box bounds '") + axis_keys[a] + "' must have hi > lo, got " + std::string(t[0]) + " " +
           std::string(t[1]));
    bounds_[a] = std::array<Real, 2>{lo, hi};
    return;
  }
  if (keyword == "xy xz yz") {
    if (numbers != 3) fail("expected three numbers before 'xy xz yz', got " + std::to_string(numbers));
    if (tilt_) fail("'xy xz yz' given twice");
    tilt_ = std::array<Real, 3>{to_real(t[0], "xy"), to_real(t[1], "xz"), to_real(t[2], "yz")};
    return;
  }
  if (keyword.empty()) fail("header line '" + shorten(line.content) + "' has no keyword (e.g. '5000 atoms')");
  if (numbers != 1) fail("unrecognised header line '" + shorten(line.content) + "'");
  const std::int64_t n = to_integer(t[0], ("count of '" + keyword + "'").c_str());
  if (n < 0) fail("negative count " + std::to_string(n) + " of '" + keyword + "'");
  if (keyword == "atoms") {
    if (atoms_) fail("'atoms' given twice");
    if (n == 0) fail("the file declares 0 atoms");
    if (n > std::numeric_limits<Index>::max())
      fail(std::to_string(n) + " atoms exceed what granheat indexes (" +
           std::to_string(std::numeric_limits<Index>::max()) + ")");
    atoms_ = n;
    return;
  }
  if (keyword == "atom types") {
    if (atom_types_) fail("'atom types' given twice");
    if (n < 1 || n > 1000000) fail("'atom types' must be in [1, 1000000], got " + std::to_string(n));
    atom_types_ = n;
    return;
  }
  // Topology: fine when absent (count 0), unsupported otherwise.
  static const char* topology[] = {"bonds", "angles",    "dihedrals", "impropers", "ellipsoids",
                                   "lines", "triangles", "bodies",    "crossterms"};
  for (const char* k : topology) {
    if (keyword != k) continue;
    if (n != 0)
      fail("the file has " + std::to_string(n) + " " + keyword +
           ": only sphere packings without topology are supported");
    return;
  }
  static const char* ignored[] = {"bond types",
                                  "angle types",
                                  "dihedral types",
                                  "improper types",
                                  "extra bond per atom",
                                  "extra angle per atom",
                                  "extra dihedral per atom",
                                  "extra improper per atom",
                                  "extra special per atom"};
  for (const char* k : ignored)
    if (keyword == k) return;
  fail("unrecognised header keyword '" + keyword + "'");
}

template <class Row>
void Parser::read_section(const std::string& section, std::int64_t count, Row&& row) {
  for (std::int64_t k = 0; k < count; ++k) {
    std::optional<Line> line = next_line();
    if (!line)
      fail("file ends after " + std::to_string(k) + " of the " + std::to_string(count) + " lines of section '" +
           section + "' (truncated file, or a header count too large?)");
    if (is_keyword_line(*line))
      fail("section '" + section + "' has only " + std::to_string(k) + " of its " + std::to_string(count) +
           " lines before '" + shorten(line->content) + "' (header count too large?)");
    row(*line);
  }
  // The next non-blank line must start a new section, or the file must end.
  pending_ = next_line();
  if (pending_ && !is_keyword_line(*pending_))
    fail("more than the " + std::to_string(count) + " lines of section '" + section +
         "' declared by the header (header count too small?)");
  if (pending_) pending_raw_ = raw_;
}

void Parser::read_atoms(const Line& keyword) {
  if (seen_atoms_) fail("second 'Atoms' section");
  seen_atoms_ = true;
  if (!atoms_) fail("'Atoms' section but no 'N atoms' line in the header");
  if (!keyword.comment.empty()) {
    const Line style = split_line(keyword.comment);
    atom_style_ = std::string(style.tokens.empty() ? std::string_view() : style.tokens.front());
    if (atom_style_ != "sphere" && atom_style_ != "granular")
      fail("atom style '" + shorten(keyword.comment) +
           "' is not supported: need 'sphere' (LAMMPS) or 'granular' (LIGGGHTS), columns "
           "id type diameter density x y z [ix iy iz]");
  }
  const std::int64_t types = atom_types_.value_or(1);
  atoms_rows_.reserve(static_cast<std::size_t>(std::min<std::int64_t>(*atoms_, 1 << 20)));
  read_section("Atoms", *atoms_, [&](const Line& line) {
    const auto& t = line.tokens;
    if (t.size() != 7 && t.size() != 10)
      fail("Atoms line has " + std::to_string(t.size()) +
           " columns; atom style sphere needs 7 (id type diameter density x y z) or 10 (+ ix iy iz)");
    AtomRow a;
    a.line = line_no_;
    a.id = to_integer(t[0], "atom id");
    if (a.id < 1) fail("atom id must be positive, got " + std::to_string(a.id));
    const std::int64_t type = to_integer(t[1], "atom type");
    if (type < 1 || type > types)
      fail("atom type " + std::to_string(type) + " of atom " + std::to_string(a.id) + " is outside [1, " +
           std::to_string(types) + "] ('atom types' in the header)");
    a.type = static_cast<int>(type);
    a.diameter = to_real(t[2], "diameter");
    if (!(a.diameter > 0)) fail("diameter of atom " + std::to_string(a.id) + " must be > 0, got " + std::string(t[2]));
    a.density = to_real(t[3], "density");
    if (!(a.density > 0)) fail("density of atom " + std::to_string(a.id) + " must be > 0, got " + std::string(t[3]));
    a.x = Vec3(to_real(t[4], "x"), to_real(t[5], "y"), to_real(t[6], "z"));
    if (t.size() == 10)
      for (int k = 7; k < 10; ++k) (void)to_integer(t[k], "image flag");
    atoms_rows_.push_back(a);
  });
}

void Parser::read_velocities() {
  if (seen_velocities_) fail("second 'Velocities' section");
  seen_velocities_ = true;
  if (!atoms_) fail("'Velocities' section but no 'N atoms' line in the header");
  velocity_rows_.reserve(static_cast<std::size_t>(std::min<std::int64_t>(*atoms_, 1 << 20)));
  read_section("Velocities", *atoms_, [&](const Line& line) {
    const auto& t = line.tokens;
    if (t.size() != 7)
      fail("Velocities line has " + std::to_string(t.size()) +
           " columns; atom style sphere needs 7 (id vx vy vz wx wy wz)");
    VelocityRow r;
    r.line = line_no_;
    r.id = to_integer(t[0], "atom id");
    r.v = Vec3(to_real(t[1], "vx"), to_real(t[2], "vy"), to_real(t[3], "vz"));
    r.w = Vec3(to_real(t[4], "wx"), to_real(t[5], "wy"), to_real(t[6], "wz"));
    velocity_rows_.push_back(r);
  });
}

LammpsData Parser::parse() {
  if (!next_raw(raw_)) throw IoError(source_ + ": empty file (a LAMMPS data file starts with a title line)");
  title_ = std::string(trim(raw_));

  // Header, up to the first section keyword.
  while (true) {
    std::optional<Line> line = next_line();
    if (!line) fail("file ends in the header: no 'Atoms' section");
    if (is_keyword_line(*line)) {
      pending_ = std::move(line);
      pending_raw_ = raw_;
      break;
    }
    parse_header_line(*line);
  }
  if (!atoms_) fail("the header has no 'N atoms' line");
  static const char* axis_keys[3] = {"xlo xhi", "ylo yhi", "zlo zhi"};
  for (int a = 0; a < 3; ++a)
    if (!bounds_[a]) fail(std::string("the header has no '") + axis_keys[a] + "' line");

  // Sections.
  while (pending_) {
    const std::string raw = pending_raw_;  // the views of `line` point into it
    const Line line = split_line(raw);
    pending_.reset();
    std::string name;
    for (auto tok : line.tokens) {
      if (!name.empty()) name += ' ';
      name += tok;
    }
    const std::int64_t types = atom_types_.value_or(1);
    if (name == "Atoms") {
      read_atoms(line);
    } else if (name == "Velocities") {
      read_velocities();
    } else if (name == "Masses") {
      if (seen_masses_) fail("second 'Masses' section");
      seen_masses_ = true;
      read_section("Masses", types, [&](const Line& l) {
        if (l.tokens.size() != 2)
          fail("Masses line needs 2 columns (type mass), got " + std::to_string(l.tokens.size()));
        (void)to_integer(l.tokens[0], "atom type");
        (void)to_real(l.tokens[1], "mass");
      });
    } else if (name == "Pair Coeffs") {
      if (seen_pair_) fail("second 'Pair Coeffs' section");
      seen_pair_ = true;
      read_section("Pair Coeffs", types, [](const Line&) {});
    } else if (name == "PairIJ Coeffs") {
      if (seen_pair_ij_) fail("second 'PairIJ Coeffs' section");
      seen_pair_ij_ = true;
      read_section("PairIJ Coeffs", types * (types + 1) / 2, [](const Line&) {});
    } else {
      fail("section '" + shorten(name) +
           "' is not supported (supported: Atoms, Velocities, Masses, Pair Coeffs, "
           "PairIJ Coeffs)");
    }
  }
  if (!seen_atoms_) fail("no 'Atoms' section");
  return finish();
}

LammpsData Parser::finish() {
  LammpsData out;
  out.title = title_;
  out.atom_style = atom_style_;
  out.atom_types = atom_types_.value_or(1);
  out.has_velocities = seen_velocities_;
  out.triclinic = tilt_.has_value();

  const Vec3 lo((*bounds_[0])[0], (*bounds_[1])[0], (*bounds_[2])[0]);
  const Vec3 hi((*bounds_[0])[1], (*bounds_[1])[1], (*bounds_[2])[1]);
  const Vec3 L = hi - lo;
  out.origin = lo;
  if (tilt_) {
    const auto& [xy, xz, yz] = *tilt_;
    if (xz != 0.0 || yz != 0.0)
      throw IoError(source_ + ": tilt xz = " + std::to_string(xz) + ", yz = " + std::to_string(yz) +
                    " is not supported: a Lees-Edwards cell has only the xy tilt (shear offset)");
    out.tilt_xy = xy;
  }
  out.cell = LeesEdwardsCell(L, 0.0);
  out.cell.set_shear_offset(out.tilt_xy);

  // Grains in increasing id.
  std::vector<std::size_t> order(atoms_rows_.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return atoms_rows_[a].id < atoms_rows_[b].id; });
  for (std::size_t k = 1; k < order.size(); ++k) {
    const AtomRow& a = atoms_rows_[order[k - 1]];
    const AtomRow& b = atoms_rows_[order[k]];
    if (a.id == b.id)
      fail(std::max(a.line, b.line), "atom id " + std::to_string(a.id) + " appears twice (lines " +
                                         std::to_string(std::min(a.line, b.line)) + " and " +
                                         std::to_string(std::max(a.line, b.line)) + ")");
  }

  // Far outside the (possibly tilted) box is a broken file, not a grain to wrap.
  const Real slack_x = std::abs(out.tilt_xy);
  for (const AtomRow& a : atoms_rows_)
    for (int k = 0; k < 3; ++k) {
      const Real margin = L[k] + (k == 0 ? slack_x : 0.0);
      if (a.x[k] < lo[k] - margin || a.x[k] > hi[k] + margin)
        fail(a.line, std::string("atom ") + std::to_string(a.id) + ": " + "xyz"[k] + " = " + std::to_string(a.x[k]) +
                         " is far outside the box [" + std::to_string(lo[k]) + ", " + std::to_string(hi[k]) + "]");
    }

  Particles& p = out.particles;
  out.lammps_id.reserve(order.size());
  out.type.reserve(order.size());
  out.line.reserve(order.size());
  for (std::size_t k : order) {
    const AtomRow& a = atoms_rows_[k];
    p.add(a.x - lo, a.diameter, a.density, options_.conductivity, options_.heat_capacity);
    out.lammps_id.push_back(a.id);
    out.type.push_back(a.type);
    out.line.push_back(a.line);
  }

  if (seen_velocities_) {
    std::vector<long> seen(order.size(), 0);
    for (const VelocityRow& r : velocity_rows_) {
      const auto it = std::lower_bound(out.lammps_id.begin(), out.lammps_id.end(), r.id);
      if (it == out.lammps_id.end() || *it != r.id)
        fail(r.line, "Velocities: atom id " + std::to_string(r.id) + " is not in the Atoms section");
      const auto g = static_cast<std::size_t>(it - out.lammps_id.begin());
      if (seen[g])
        fail(r.line, "Velocities: atom id " + std::to_string(r.id) + " appears twice (lines " +
                         std::to_string(seen[g]) + " and " + std::to_string(r.line) + ")");
      seen[g] = r.line;
      p.velocity[g] = r.v;
      p.angular_velocity[g] = r.w;
    }
  }
  for (std::size_t g = 0; g < p.size(); ++g) out.cell.wrap(p.position[g], p.velocity[g]);
  return out;
}

}  // namespace

LammpsData parse_lammps_data(std::istream& in, const std::string& source, const LammpsDataOptions& options) {
  Parser parser(in, source, options);
  return parser.parse();
}

LammpsData read_lammps_data(const std::string& path, const LammpsDataOptions& options) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw IoError(path + ": is a directory, not a LAMMPS data file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open: " + std::strerror(errno));
  return parse_lammps_data(in, path, options);
}

namespace {

// The shear offset as LAMMPS's xy tilt, in [-Lx/2, Lx/2] (the offset is
// defined modulo Lx).
Real lammps_tilt(const LeesEdwardsCell& cell) {
  const Real lx = cell.lengths().x();
  return cell.shear_offset() - lx * std::round(cell.shear_offset() / lx);
}

// The same grain's image inside LAMMPS's parallelepiped: x shifted by
// whole Lx so that x - xy y / Ly is in [0, Lx).
Vec3 in_tilted_box(const Vec3& x, const Vec3& L, Real xy) {
  Vec3 out = x;
  out.x() -= L.x() * std::floor((x.x() - xy * x.y() / L.y()) / L.x());
  return out;
}

// LAMMPS atom ids: granheat id + 1 (the grain's identity, whatever its index).
long long atom_id(const Particles& p, std::size_t i) {
  return (i < p.id.size() ? static_cast<long long>(p.id[i]) : static_cast<long long>(i)) + 1;
}

}  // namespace

void write_lammps_data(const std::string& path, const Particles& p, const LeesEdwardsCell& cell,
                       const std::string& title) {
  io::AtomicFile file(path);
  std::FILE* f = file.get();
  const Vec3& L = cell.lengths();
  std::string t = title;
  std::replace(t.begin(), t.end(), '\n', ' ');
  std::fprintf(f, "%s\n\n%zu atoms\n1 atom types\n\n", t.c_str(), p.size());
  std::fprintf(f, "0 %.17g xlo xhi\n0 %.17g ylo yhi\n0 %.17g zlo zhi\n", L.x(), L.y(), L.z());
  // No tilt line for a zero offset, so that LIGGGHTS (broken triclinic) can read it.
  const Real xy = lammps_tilt(cell);
  if (xy != 0.0) std::fprintf(f, "%.17g 0 0 xy xz yz\n", xy);
  std::fprintf(f, "\nAtoms # sphere\n\n");
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Real d = p.diameter[i];
    const Real density = p.mass[i] / (std::numbers::pi * d * d * d / 6.0);
    const Vec3 x = in_tilted_box(p.position[i], L, xy);
    std::fprintf(f, "%lld 1 %.17g %.17g %.17g %.17g %.17g 0 0 0\n", atom_id(p, i), d, density, x.x(), x.y(), x.z());
  }
  std::fprintf(f, "\nVelocities\n\n");
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3& v = p.velocity[i];
    const Vec3& w = p.angular_velocity[i];
    std::fprintf(f, "%lld %.17g %.17g %.17g %.17g %.17g %.17g\n", atom_id(p, i), v.x(), v.y(), v.z(), w.x(), w.y(),
                 w.z());
  }
  file.commit();
}

void write_lammps_dump(const std::string& path, const std::vector<DumpFrame>& frames) {
  io::AtomicFile file(path);
  std::FILE* f = file.get();
  for (const DumpFrame& frame : frames) {
    const Particles& p = *frame.particles;
    const Vec3& L = frame.cell.lengths();
    const Real xy = lammps_tilt(frame.cell);
    std::fprintf(f, "ITEM: TIMESTEP\n%ld\nITEM: NUMBER OF ATOMS\n%zu\n", frame.timestep, p.size());
    // Triclinic bounds: the bounding box of the parallelepiped, then the tilt.
    std::fprintf(f, "ITEM: BOX BOUNDS xy xz yz pp pp pp\n%.17g %.17g %.17g\n0 %.17g 0\n0 %.17g 0\n",
                 std::min<Real>(0.0, xy), L.x() + std::max<Real>(0.0, xy), xy, L.y(), L.z());
    std::fprintf(f, "ITEM: ATOMS id type x y z vx vy vz radius omegax omegay omegaz temperature\n");
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Vec3 x = in_tilted_box(p.position[i], L, xy);
      const Vec3& v = p.velocity[i];
      const Vec3& w = p.angular_velocity[i];
      const Real temperature = i < frame.temperature.size() ? frame.temperature[i] : 0.0;
      std::fprintf(f, "%lld 1 %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", atom_id(p, i),
                   x.x(), x.y(), x.z(), v.x(), v.y(), v.z(), 0.5 * p.diameter[i], w.x(), w.y(), w.z(), temperature);
    }
  }
  file.commit();
}

}  // namespace granheat
