#pragma once
// Text scanning shared by the model readers (ASCII STL, OFF, OBJ, PLY): tokens with line numbers
// for messages, numbers parsed locale-free with std::from_chars and refused when not finite.
#include <cstdint>
#include <string>
#include <string_view>

namespace cutcell::io {

// A token as shown in a message: quoted and cut to 40 characters, or "end of file".
std::string shown(std::string_view token);
bool iequals(std::string_view a, std::string_view b);
// What is wrong with a token that should be a finite number, or empty (and `value` set) if
// nothing is.
std::string number_problem(std::string_view token, double& value);
// Whole-token parses; false if the token is not entirely a number of that kind.
bool parse_integer(std::string_view token, std::int64_t& value);
bool parse_count(std::string_view token, std::uint64_t& value);

// Whitespace-separated tokens over a whole text (ASCII STL, a PLY body), counting lines.
class TokenStream {
 public:
  TokenStream(std::string_view text, std::string source, std::size_t first_line = 1);
  bool at_end();
  std::string_view token();
  std::string rest_of_line();
  // A finite double; an error naming the line otherwise.
  double number();
  [[noreturn]] void error(const std::string& what) const;
  std::string position() const;  // "file:line"
  std::size_t line() const { return line_; }
  std::uint64_t bytes_left() const { return text_.size() - pos_; }
  // Whether all that is left are NUL bytes and white space.
  bool only_padding_left() const;

 private:
  void skip_space();
  std::string_view text_;
  std::string source_;
  std::size_t pos_ = 0;
  std::size_t line_;
};

// The tokens of one line (OFF, OBJ, a PLY header).
class Line {
 public:
  Line(std::string_view text, const std::string& source, std::size_t number) : text_(text), source_(source), number_(number) {}
  bool at_end();
  std::string_view token();  // empty at the end of the line
  std::string_view peek();
  std::size_t tokens_left() const;
  double number();                          // a finite double, or an error naming the line
  std::uint64_t count(const char* what);    // a non-negative integer, or an error
  [[noreturn]] void error(const std::string& what) const;
  std::size_t number_of_line() const { return number_; }

 private:
  std::string_view text_;
  const std::string& source_;
  std::size_t number_;
  std::size_t pos_ = 0;
};

// Lines of a text, with an optional comment character ('\0': none) cut off each line.
class LineScanner {
 public:
  LineScanner(const std::string& bytes, std::string source, char comment);
  bool at_end() const { return pos_ >= text_.size(); }
  Line next();
  Line next_nonblank();  // an error at the end of the file
  std::uint64_t bytes_left() const { return text_.size() - pos_; }
  std::size_t offset() const { return pos_; }
  std::size_t line() const { return line_; }

 private:
  std::string_view text_;
  std::string source_;
  char comment_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
};

}  // namespace cutcell::io
