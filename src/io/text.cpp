#include "io/text.hpp"

#include <cutcell/error.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>

namespace cutcell::io {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }
bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

bool has_bom(std::string_view s) { return s.size() >= 3 && s.substr(0, 3) == "\xEF\xBB\xBF"; }

}  // namespace

std::string number_problem(std::string_view t, double& v) {
  auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec == std::errc::invalid_argument || p != t.data() + t.size()) return "expected a number, found " + shown(t);
  if (ec == std::errc::result_out_of_range || !std::isfinite(v)) return "number " + shown(t) + " is out of range or not finite";
  v += 0.0;  // -0.0 becomes +0.0, so that it welds with 0.0
  return {};
}

std::string shown(std::string_view t) {
  if (t.empty()) return "end of file";
  // Control and non-ASCII bytes are shown as \xNN: a message must not put raw bytes on a terminal.
  std::string out = "'";
  for (char c : t.substr(0, 40)) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7F) {
      out += c;
    } else {
      static constexpr char hex[] = "0123456789ABCDEF";
      out += "\\x";
      out += hex[u >> 4];
      out += hex[u & 15];
    }
  }
  return out + "'";
}

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

bool parse_integer(std::string_view t, std::int64_t& value) {
  auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  return !t.empty() && ec == std::errc() && p == t.data() + t.size();
}

bool parse_count(std::string_view t, std::uint64_t& value) {
  auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  return !t.empty() && ec == std::errc() && p == t.data() + t.size();
}

// ---- TokenStream ------------------------------------------------------------------------------------

TokenStream::TokenStream(std::string_view text, std::string source, std::size_t first_line)
    : text_(text), source_(std::move(source)), pos_(has_bom(text) ? 3 : 0), line_(first_line) {}

void TokenStream::skip_space() {
  while (pos_ < text_.size() && is_space(text_[pos_])) {
    if (text_[pos_] == '\n') ++line_;
    ++pos_;
  }
}

bool TokenStream::at_end() {
  skip_space();
  return pos_ >= text_.size();
}

std::string_view TokenStream::token() {
  skip_space();
  const std::size_t b = pos_;
  while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
  return text_.substr(b, pos_ - b);
}

bool TokenStream::only_padding_left() const {
  return std::all_of(text_.begin() + std::ptrdiff_t(pos_), text_.end(), [](char c) { return c == '\0' || is_space(c); });
}

std::string TokenStream::rest_of_line() {
  while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t')) ++pos_;
  const std::size_t b = pos_;
  while (pos_ < text_.size() && text_[pos_] != '\n' && text_[pos_] != '\r') ++pos_;
  return std::string(text_.substr(b, pos_ - b));
}

double TokenStream::number() {
  double v = 0;
  if (auto why = number_problem(token(), v); !why.empty()) error(why);
  return v;
}

std::string TokenStream::position() const { return source_ + ":" + std::to_string(line_); }

void TokenStream::error(const std::string& what) const {
  fail(ErrorKind::BadInput, position() + ": " + what + (pos_ >= text_.size() ? " at the end of the file (truncated?)" : ""));
}

// ---- Line ---------------------------------------------------------------------------------------

bool Line::at_end() {
  while (pos_ < text_.size() && is_blank(text_[pos_])) ++pos_;
  return pos_ >= text_.size();
}

std::string_view Line::token() {
  at_end();
  const std::size_t b = pos_;
  while (pos_ < text_.size() && !is_blank(text_[pos_])) ++pos_;
  return text_.substr(b, pos_ - b);
}

std::string_view Line::peek() {
  const auto keep = pos_;
  const auto t = token();
  pos_ = keep;
  return t;
}

std::size_t Line::tokens_left() const {
  std::size_t n = 0;
  for (std::size_t p = pos_; p < text_.size();) {
    while (p < text_.size() && is_blank(text_[p])) ++p;
    if (p >= text_.size()) break;
    ++n;
    while (p < text_.size() && !is_blank(text_[p])) ++p;
  }
  return n;
}

double Line::number() {
  double v = 0;
  if (auto why = number_problem(token(), v); !why.empty()) error(why);
  return v;
}

std::uint64_t Line::count(const char* what) {
  const auto t = token();
  std::uint64_t v = 0;
  if (!parse_count(t, v)) error(std::string("expected a ") + what + " (a non-negative integer), found " + (t.empty() ? "the end of the line" : shown(t)));
  return v;
}

void Line::error(const std::string& what) const { fail(ErrorKind::BadInput, source_ + ":" + std::to_string(number_) + ": " + what); }

// ---- LineScanner --------------------------------------------------------------------------------

LineScanner::LineScanner(const std::string& bytes, std::string source, char comment)
    : text_(bytes), source_(std::move(source)), comment_(comment), pos_(has_bom(bytes) ? 3 : 0) {}

Line LineScanner::next() {
  const std::size_t b = std::min(pos_, text_.size());
  std::size_t e = text_.find('\n', b);
  if (e == std::string_view::npos) e = text_.size();
  pos_ = std::min(e + 1, text_.size());
  auto content = text_.substr(b, e - b);
  if (comment_ != '\0') content = content.substr(0, content.find(comment_));
  return Line(content, source_, line_++);
}

Line LineScanner::next_nonblank() {
  for (;;) {
    if (at_end()) fail(ErrorKind::BadInput, source_ + ":" + std::to_string(line_) + ": unexpected end of the file (truncated?)");
    Line l = next();
    if (!l.at_end()) return l;
  }
}

}  // namespace cutcell::io
