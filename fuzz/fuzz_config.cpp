// libFuzzer target: arbitrary bytes -> granheat::parse_config.
//
// Input layout: the bytes up to the first NUL are the TOML text; what follows
// is a '\n'-separated list of "section.key=value" overrides (so the override
// parser is fuzzed too). A ConfigError naming a key is the expected outcome
// for bad input; any other exception (including another granheat::Error), a
// crash, a hang or a sanitizer report is a finding. For accepted input we
// also check that
//  - the derived parameters are finite and positive where they must be (an
//    accepted config must not give a zero, infinite or NaN time step), and
//  - the documented round trip holds: parse_config(config_to_toml(c))
//    succeeds and prints the same text.
#include <cmath>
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
  } catch (const granheat::ConfigError& e) {
    // Rejected: fine if the message names the key.
    const std::string what = e.what();
    if (e.key.empty() || what.rfind("config error: " + e.key + ": ", 0) != 0) {
      finding("ConfigError without a key or with a malformed message", what);
    }
    return 0;
  } catch (const granheat::Error& e) {
    finding("parse_config threw a granheat::Error that is not a ConfigError", e.what());
  }

  // Accepted: the derived parameters and the round trip must work.
  const granheat::DerivedParameters d = granheat::derive_parameters(config);
  const auto positive = [](double x) { return std::isfinite(x) && x > 0; };
  if (!positive(d.grain_mass) || !positive(d.normal_stress) || !positive(d.kappa) || !positive(d.contact_time) ||
      !positive(d.time_step) || !std::isfinite(d.shear_rate) || d.shear_rate < 0 || !std::isfinite(d.inertial_number) ||
      !std::isfinite(d.damping_ratio)) {
    finding("accepted config with non-finite or non-positive derived parameters", granheat::config_to_toml(config));
  }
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
