// libFuzzer target: arbitrary bytes -> granheat::parse_config.
//
// Input layout: the bytes up to the first NUL are the TOML text; what follows
// is a '\n'-separated list of "section.key=value" overrides (so the override
// parser is fuzzed too). A ConfigError / granheat::Error is the expected
// outcome for bad input; any other exception, a crash or a sanitizer report
// is a finding. For accepted input we also check the documented round trip:
// parse_config(config_to_toml(c)) must succeed and print the same text.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "granheat/core/error.hpp"
#include "granheat/scenario/config.hpp"

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_config: %s\n%s\n", what, detail.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::size_t nul = input.find('\0');
  const std::string text(input.substr(0, nul));
  std::vector<std::string> overrides;
  if (nul != std::string_view::npos) {
    std::string_view rest = input.substr(nul + 1);
    while (!rest.empty()) {
      const std::size_t eol = rest.find('\n');
      overrides.emplace_back(rest.substr(0, eol));
      if (eol == std::string_view::npos) break;
      rest.remove_prefix(eol + 1);
    }
  }

  granheat::Config config;
  try {
    config = granheat::parse_config(text, overrides, "<fuzz>");
  } catch (const granheat::Error&) {
    return 0;  // rejected with a proper message: fine
  }

  // Accepted: the derived parameters and the round trip must work.
  (void)granheat::derive_parameters(config);
  const std::string printed = granheat::config_to_toml(config);
  std::string reprinted;
  try {
    reprinted = granheat::config_to_toml(granheat::parse_config(printed, {}, "<fuzz round trip>"));
  } catch (const granheat::Error& e) {
    finding("config_to_toml output rejected by parse_config", std::string(e.what()) + "\n" + printed);
  }
  if (reprinted != printed) finding("round trip not stable", printed + "\n----\n" + reprinted);
  return 0;
}
