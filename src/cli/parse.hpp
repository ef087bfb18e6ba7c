#pragma once
// Option values: numbers parsed locale-free, with a usage error that names the option.
#include <cutcell/error.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <set>
#include <string>
#include <vector>

namespace cutcell::cli {

inline double parse_number(const std::string& option, const std::string& text) {
  double v = 0;
  const char* end = text.data() + text.size();
  auto [p, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || p != end || !std::isfinite(v))
    fail(ErrorKind::Usage, "--" + option + ": '" + text + "' is not a number");
  return v;
}

inline std::vector<double> parse_numbers(const std::string& option, const std::string& text, std::size_t count) {
  std::vector<double> out;
  for (std::size_t b = 0;;) {
    const std::size_t e = text.find(',', b);
    out.push_back(parse_number(option, text.substr(b, e == std::string::npos ? std::string::npos : e - b)));
    if (e == std::string::npos) break;
    b = e + 1;
  }
  if (out.size() != count)
    fail(ErrorKind::Usage, "--" + option + " takes " + std::to_string(count) + " comma-separated numbers, got '" + text + "'");
  return out;
}

// A comma-separated list of names, each one of `allowed`; a usage error names the first other one.
inline std::set<std::string> parse_choices(const std::string& option, const std::string& text,
                                           const std::vector<std::string>& allowed) {
  std::set<std::string> out;
  std::string all;
  for (const auto& a : allowed) all += (all.empty() ? "" : ", ") + a;
  for (std::size_t b = 0;;) {
    const std::size_t e = text.find(',', b);
    const std::string name = text.substr(b, e == std::string::npos ? std::string::npos : e - b);
    if (std::find(allowed.begin(), allowed.end(), name) == allowed.end())
      fail(ErrorKind::Usage, "--" + option + ": unknown name '" + name + "' (" + all + ")");
    out.insert(name);
    if (e == std::string::npos) break;
    b = e + 1;
  }
  return out;
}

}  // namespace cutcell::cli
