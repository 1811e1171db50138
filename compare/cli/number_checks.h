// CLI11 validators for numeric options with one short message ("--x: must be > 0, is -1"),
// in place of CLI11's PositiveNumber, whose message prints the whole double range.
#pragma once

#include <CLI/CLI.hpp>
#include <cmath>
#include <string>

namespace smap::cli {

/// A finite number > 0 (strict) or >= 0.
inline CLI::Validator number_at_least_zero(bool strict) {
  return CLI::Validator(
      [strict](std::string& text) -> std::string {
        double v = 0.0;
        const bool ok =
            CLI::detail::lexical_cast(text, v) && std::isfinite(v) && (strict ? v > 0.0 : v >= 0.0);
        return ok ? std::string() : (strict ? "must be > 0, is " : "must be >= 0, is ") + text;
      },
      strict ? "> 0" : ">= 0");
}

inline CLI::Validator positive() { return number_at_least_zero(true); }
inline CLI::Validator non_negative() { return number_at_least_zero(false); }

}  // namespace smap::cli
