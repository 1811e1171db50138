// The one exception type for bad input files: names the file, the 1-based line, the
// offending token and the problem, so that the CLI can print `file:line: message`.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>

namespace smap::datasets {

class ParseError : public std::runtime_error {
 public:
  /// line = 0 means "the file as a whole" (e.g. it cannot be opened); token may be empty.
  ParseError(std::string file, std::size_t line, std::string message, std::string token = {})
      : std::runtime_error(format(file, line, message, token)),
        file_(std::move(file)),
        line_(line),
        message_(std::move(message)),
        token_(std::move(token)) {}

  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }
  const std::string& message() const { return message_; }
  const std::string& token() const { return token_; }

 private:
  static std::string format(const std::string& file, std::size_t line, const std::string& message,
                            const std::string& token) {
    std::string s = file;
    if (line != 0) s += ":" + std::to_string(line);
    s += ": " + message;
    if (!token.empty()) s += " ('" + token + "')";
    return s;
  }

  std::string file_;
  std::size_t line_;
  std::string message_;
  std::string token_;
};

}  // namespace smap::datasets
