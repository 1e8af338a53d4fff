#include "granheat/scenario/sweep.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

#include "granheat/core/error.hpp"

namespace granheat {

namespace {

namespace fs = std::filesystem;

// TOML text of a scalar value (what --set takes).
std::string value_text(const toml::node& v, const std::string& key) {
  if (const toml::array* a = v.as_array()) {
    std::string out = "[";
    for (std::size_t k = 0; k < a->size(); ++k) out += (k ? ", " : "") + value_text(*a->get(k), key);
    return out + "]";
  }
  if (!v.is_value() || v.is_date_time() || v.is_date() || v.is_time())
    throw ConfigError(key, "sweep values must be numbers, booleans, strings or arrays of them");
  std::ostringstream s;
  if (const auto* const d = v.as_floating_point()) {
    // Shortest text that reads back to the same double, always a TOML float.
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, d->get());
    std::string t(buf, r.ptr);
    if (std::isfinite(d->get()) && t.find_first_of(".e") == std::string::npos) t += ".0";
    return t;
  }
  v.visit([&s](const auto& value) {
    if constexpr (toml::is_value<decltype(value)>) s << value;
  });
  return s.str();
}

// Value text for a file name: no quotes, nothing a shell or file system minds.
std::string name_part(const std::string& key, const std::string& value) {
  std::string v;
  for (const char c : value)
    if (c == ',')
      v += '_';
    else if (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '+' || c == '_')
      v += c;
  const std::string leaf = key.substr(key.rfind('.') + 1);
  return leaf + "=" + (v.empty() ? "x" : v);
}

std::string resolve(const fs::path& dir, const std::string& p) {
  const fs::path q(p);
  return (q.is_absolute() ? q : dir / q).lexically_normal().string();
}

const std::vector<std::string> kTopKeys = {"base", "output_dir", "mode", "steady_from_strain", "set", "sweep"};

}  // namespace

Sweep parse_sweep(const std::string& text, const std::string& path) {
  toml::table doc;
  try {
    doc = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << path << ":" << e.source().begin.line << ":" << e.source().begin.column << ": " << e.description();
    throw ConfigError("sweep", s.str());
  }
  for (const auto& [k, v] : doc)
    if (std::find(kTopKeys.begin(), kTopKeys.end(), std::string(k.str())) == kTopKeys.end())
      throw ConfigError(std::string(k.str()),
                        "unknown sweep key (expected one of base, output_dir, mode, "
                        "steady_from_strain, [set], [sweep])");
  const fs::path dir = fs::path(path).parent_path();
  Sweep sw;
  sw.path = path;
  const auto base = doc["base"].value<std::string>();
  if (!base) throw ConfigError("base", doc.contains("base") ? "must be a string" : "missing: the base config file");
  sw.base = resolve(dir, *base);
  const auto out = doc["output_dir"].value<std::string>();
  if (!out || out->empty())
    throw ConfigError("output_dir", doc.contains("output_dir") ? "must be a non-empty string" : "missing");
  sw.output_dir = resolve(dir, *out);
  sw.mode = doc["mode"].value_or(std::string("product"));
  if (doc.contains("mode") && !doc["mode"].is_string()) throw ConfigError("mode", "must be a string");
  if (sw.mode != "product" && sw.mode != "zip")
    throw ConfigError("mode", R"(must be "product" or "zip", not ")" + sw.mode + "\"");
  if (doc.contains("steady_from_strain")) {
    const auto s = doc["steady_from_strain"].value<double>();
    if (!s || !std::isfinite(*s) || *s < 0) throw ConfigError("steady_from_strain", "must be a number >= 0");
    sw.steady_from_strain = *s;
  }

  std::vector<std::string> fixed;
  if (doc.contains("set")) {
    const toml::table* set = doc["set"].as_table();
    if (set == nullptr) throw ConfigError("set", "must be a table of dotted config keys to values");
    for (const auto& [k, v] : *set) fixed.push_back(std::string(k.str()) + "=" + value_text(v, std::string(k.str())));
  }
  const toml::table* table = doc["sweep"].as_table();
  if (table == nullptr || table->empty())
    throw ConfigError("sweep", "missing or empty: give [sweep] with dotted config keys to lists of values");
  const std::vector<std::string> known = config_keys();
  std::vector<std::vector<std::string>> values;
  for (const auto& [k, v] : *table) {
    const std::string key(k.str());
    if (std::find(known.begin(), known.end(), key) == known.end())
      throw ConfigError("sweep." + key, "not a config key (write it dotted and quoted: \"material.friction\")");
    const toml::array* list = v.as_array();
    if (list == nullptr || list->empty()) throw ConfigError("sweep." + key, "must be a non-empty list of values");
    std::vector<std::string> texts;
    for (const auto& item : *list) texts.push_back(value_text(item, "sweep." + key));
    sw.swept_keys.push_back(key);
    values.push_back(std::move(texts));
  }
  // Combinations, the first key varying slowest.
  std::vector<std::vector<std::size_t>> combos;
  if (sw.mode == "zip") {
    for (std::size_t k = 1; k < values.size(); ++k)
      if (values[k].size() != values[0].size())
        throw ConfigError("sweep." + sw.swept_keys[k], "zip mode needs lists of equal length (" +
                                                           std::to_string(values[k].size()) + " vs " +
                                                           std::to_string(values[0].size()) + ")");
    for (std::size_t r = 0; r < values[0].size(); ++r) combos.emplace_back(values.size(), r);
  } else {
    std::size_t total = 1;
    for (const auto& v : values) {
      total *= v.size();
      if (total > 1000000) throw ConfigError("sweep", "more than a million runs");
    }
    for (std::size_t r = 0; r < total; ++r) {
      std::vector<std::size_t> idx(values.size());
      std::size_t rest = r;
      for (std::size_t k = values.size(); k-- > 0;) {
        idx[k] = rest % values[k].size();
        rest /= values[k].size();
      }
      combos.push_back(std::move(idx));
    }
  }
  // A directory opens as a stream that reads as empty, i.e. as the default
  // config: refused by name.
  std::error_code ec;
  if (fs::is_directory(sw.base, ec))
    throw ConfigError("base", "'" + sw.base + "' is a directory: base must name a config file (TOML)");
  std::ifstream base_file(sw.base);
  if (!base_file) throw ConfigError("base", "cannot read the base config '" + sw.base + "'");
  std::ostringstream base_text;
  base_text << base_file.rdbuf();
  if (base_file.bad()) throw ConfigError("base", "cannot read the base config '" + sw.base + "': read error");
  const int width = std::max<int>(3, static_cast<int>(std::to_string(combos.size()).size()));
  for (std::size_t r = 0; r < combos.size(); ++r) {
    SweepRun run;
    std::string index = std::to_string(r);
    run.name = std::string(static_cast<std::size_t>(width) - std::min<std::size_t>(width, index.size()), '0') + index;
    run.overrides = fixed;
    for (std::size_t k = 0; k < values.size(); ++k) {
      const std::string& v = values[k][combos[r][k]];
      run.parameters.emplace_back(sw.swept_keys[k], v);
      run.overrides.push_back(sw.swept_keys[k] + "=" + v);
      run.name.append("_").append(name_part(sw.swept_keys[k], v));  // not "_" + ...: GCC 12 -Wrestrict false positive
    }
    try {
      run.config = parse_config(base_text.str(), run.overrides, sw.base, fs::path(sw.base).parent_path().string());
    } catch (const ConfigError& e) {
      const std::string prefix = "config error: " + e.key + ": ";
      std::string why = e.what();
      if (why.rfind(prefix, 0) == 0) why = why.substr(prefix.size());
      throw ConfigError(e.key, "in sweep run " + run.name + ": " + why);
    }
    run.config.output.file = (fs::path(sw.output_dir) / (run.name + ".h5")).string();
    sw.runs.push_back(std::move(run));
  }
  return sw;
}

Sweep load_sweep(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError("sweep", "cannot read the sweep file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_sweep(text.str(), path);
}

}  // namespace granheat
