#pragma once
// The identity of a run's config, to tell whether an output or a checkpoint
// belongs to the run about to use it (restart, batch --resume), and the
// keys in which two configs differ, to say why not.
#include <cstddef>
#include <string>
#include <vector>

#include "granheat/scenario/config.hpp"

namespace granheat {

// A hash (16 hex digits) of the resolved config, output.file and
// output.compression aside: the same run may be continued into, or planned
// under, another spelling of its path, and compression changes no result.
std::string config_hash(const Config& config);

// The keys whose resolved values differ between two configs given as TOML
// text (each parsed through parse_config, defaults filled), output.file
// and output.compression aside, as "key: A -> B", in config_keys() order; at most `max_keys`, then
// one "... and N more". A text that does not parse gives one entry saying so.
std::vector<std::string> config_differences(const std::string& a_toml, const std::string& b_toml,
                                            std::size_t max_keys = 10);

// The differences joined into one line ("k1: a -> b; k2: ...").
std::string join_differences(const std::vector<std::string>& differences);

}  // namespace granheat
