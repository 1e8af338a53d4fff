#pragma once
// Error types. Every user-facing failure is one of these, with a message that
// names what was wrong (the config key, the file, the step and grain).
#include <stdexcept>
#include <string>

namespace granheat {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Bad configuration: `key` is the dotted config key ("material.friction").
struct ConfigError : Error {
  ConfigError(const std::string& key, const std::string& why) : Error("config error: " + key + ": " + why), key(key) {}
  std::string key;
};

struct IoError : Error {
  using Error::Error;
};

// The simulation became unphysical (NaN, runaway overlap, energy growth).
struct NumericalError : Error {
  using Error::Error;
};

// A stop (SIGINT / SIGTERM, core/stop_flag.hpp) that arrived in the middle
// of a step: the state is part-way through it, so the run ends interrupted
// with its last checkpoint, not a new one.
struct Interrupted : Error {
  using Error::Error;
};

}  // namespace granheat
