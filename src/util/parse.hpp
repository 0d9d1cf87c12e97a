#pragma once
// Strict number parsing for text formats: a whole token must be a finite number.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace interpslam {

// Parses a finite double from the whole token (no trailing characters, no NaN/inf).
std::optional<double> parseFinite(std::string_view token);

// Splits into fields on whitespace (spaces, tabs, CR) and commas (CSV files such as EuRoC).
std::vector<std::string> splitWhitespace(std::string_view line);

// Trims leading/trailing whitespace (including CR).
std::string_view trim(std::string_view s);

}  // namespace interpslam
