#include "granheat/scenario/config_hash.hpp"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <map>
#include <sstream>
#include <utility>

#include <toml++/toml.h>

#include "granheat/core/error.hpp"

namespace granheat {
namespace {

// The keys that name where and how a run writes, not what it computes.
constexpr const char* kOutputFileKey = "output.file";
constexpr const char* kOutputCompressionKey = "output.compression";
constexpr const char* kOutputFlushKey = "output.flush_every_seconds";

// FNV-1a, 64 bits: stable across builds and platforms (std::hash is not).
std::uint64_t fnv1a(const std::string& text) {
  std::uint64_t h = 14695981039346656037ULL;
  for (const char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ULL;
  }
  return h;
}

// key -> value (TOML text) of every leaf of a table, keys dotted.
void flatten(const toml::table& table, const std::string& prefix, std::map<std::string, std::string>& out) {
  for (const auto& [key, node] : table) {
    const std::string name = prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str());
    if (const toml::table* sub = node.as_table()) {
      flatten(*sub, name, out);
      continue;
    }
    if (const auto* x = node.as_floating_point()) {  // shortest text that reads back: 0.4, not 0.40000000000000002
      char text[32];
      auto* const end = std::to_chars(text, text + sizeof text, x->get()).ptr;
      out[name] = std::string(text, end);
      continue;
    }
    std::ostringstream value;
    node.visit([&](const auto& v) { value << v; });
    out[name] = value.str();
  }
}

// The resolved config of `text` as key -> value.
std::map<std::string, std::string> resolved_values(const std::string& text) {
  std::map<std::string, std::string> values;
  flatten(toml::parse(config_to_toml(parse_config(text))), "", values);
  values.erase(kOutputFileKey);
  values.erase(kOutputCompressionKey);
  values.erase(kOutputFlushKey);
  return values;
}

}  // namespace

std::string config_hash(const Config& config) {
  Config identity = config;
  identity.output.file.clear();
  identity.output.compression = Config{}.output.compression;
  identity.output.flush_every_seconds = Config{}.output.flush_every_seconds;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(fnv1a(config_to_toml(identity))));
  return hex;
}

std::vector<std::string> config_differences(const std::string& a_toml, const std::string& b_toml,
                                            std::size_t max_keys) {
  std::map<std::string, std::string> a, b;
  try {
    a = resolved_values(a_toml);
    b = resolved_values(b_toml);
  } catch (const std::exception& e) {  // ConfigError, toml::parse_error
    return {std::string("the configs cannot be compared: ") + e.what()};
  }
  std::vector<std::string> keys = config_keys();
  for (const auto& [key, value] : a)  // keys config_keys() does not list (none today)
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
  for (const auto& [key, value] : b)
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
  std::vector<std::string> out;
  std::size_t differing = 0;
  for (const std::string& key : keys) {
    const auto ia = a.find(key), ib = b.find(key);
    const std::string va = ia == a.end() ? "(absent)" : ia->second, vb = ib == b.end() ? "(absent)" : ib->second;
    if (va == vb) continue;
    if (++differing > max_keys) continue;
    std::string line = key;
    line += ": ";
    line += va;
    line += " -> ";
    line += vb;
    out.push_back(std::move(line));
  }
  if (differing > max_keys) out.push_back("... and " + std::to_string(differing - max_keys) + " more");
  return out;
}

std::string join_differences(const std::vector<std::string>& differences) {
  std::string s;
  for (const std::string& d : differences) s += (s.empty() ? "" : "; ") + d;
  return s;
}

}  // namespace granheat
