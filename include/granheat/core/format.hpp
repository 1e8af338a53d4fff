#pragma once
// printf-style formatting into a std::string (log and progress lines).

#include <cstdio>
#include <string>

namespace granheat {

template <class... Args>
std::string format(const char* fmt, Args... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);  // NOLINT(cppcoreguidelines-pro-type-vararg)
  return buf;
}

}  // namespace granheat
