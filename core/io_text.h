// Number and token scanning shared by the text readers (OBJ, ASCII STL, ASCII
// PLY). Everything works on a [begin, end) byte range and never reads past it.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <string>

namespace aq::detail {

inline bool isTextSpace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

/// Clinger's fast path: at most 15 significant digits and a decimal exponent
/// within ±22 give exactly strtod's correctly rounded value with one IEEE
/// multiplication or division (both operands exact). Anything else (more
/// digits, inf/nan, hex, a number glued to other text) returns false and is
/// left to strtod, which is slow in the wasm libc: most of a large text
/// file's load time there. On success *stop is the first byte after the number.
inline bool fastNumber(const char* p, const char* end, double* value, const char** stop) {
  static constexpr double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                      1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                      1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  const char* s = p;
  bool negative = false;
  if (s < end && (*s == '-' || *s == '+')) negative = *s++ == '-';
  uint64_t mantissa = 0;
  int digits = 0, exponent = 0;
  bool any = false;
  auto digit = [&](bool fraction) {
    if (mantissa != 0 || *s != '0') ++digits;
    mantissa = mantissa * 10 + static_cast<uint64_t>(*s - '0');
    if (fraction) --exponent;
    any = true;
    ++s;
  };
  while (s < end && *s >= '0' && *s <= '9' && digits <= 15) digit(false);
  if (s < end && *s == '.') {
    ++s;
    while (s < end && *s >= '0' && *s <= '9' && digits <= 15) digit(true);
  }
  if (!any || digits > 15) return false;
  if (s < end && (*s == 'e' || *s == 'E')) {
    ++s;
    bool negative_exponent = false;
    if (s < end && (*s == '-' || *s == '+')) negative_exponent = *s++ == '-';
    int e = 0, e_digits = 0;
    while (s < end && *s >= '0' && *s <= '9' && e_digits < 4) {
      e = e * 10 + (*s++ - '0');
      ++e_digits;
    }
    if (e_digits == 0) return false;
    exponent += negative_exponent ? -e : e;
  }
  if (s < end && !isTextSpace(*s) && *s != '\0') return false;
  if (exponent < -22 || exponent > 22) return false;
  double v = static_cast<double>(mantissa);  // exact: at most 15 digits < 2^53
  v = exponent < 0 ? v / kPow10[-exponent] : v * kPow10[exponent];
  *value = negative ? -v : v;
  *stop = s;
  return true;
}

/// The token [begin, end) as a number: any form strtod accepts, the whole token.
inline bool parseNumber(const char* begin, const char* end, double* value) {
  const char* stop = nullptr;
  if (fastNumber(begin, end, value, &stop) && stop == end) return true;
  if (begin == end || end - begin > 512) return false;
  const std::string token(begin, end);  // NUL-terminated for strtod
  char* parsed_end = nullptr;
  *value = std::strtod(token.c_str(), &parsed_end);
  return parsed_end == token.c_str() + token.size();
}

/// Whitespace-separated tokens of a text with the line each one starts on
/// (1-based; "\r\n", "\n" and a missing final newline all work).
class TextTokens {
 public:
  TextTokens(const char* begin, const char* end) : p_(begin), end_(end) {}

  /// False at the end of the text; else the next token's bounds.
  bool next(const char** begin, const char** end) {
    skipSpace();
    if (p_ >= end_) return false;
    *begin = p_;
    while (p_ < end_ && !isTextSpace(*p_)) ++p_;
    *end = p_;
    return true;
  }
  bool next(std::string* token) {
    const char *b, *e;
    if (!next(&b, &e)) return false;
    token->assign(b, e);
    return true;
  }
  /// Saved position, to look ahead a token and go back.
  struct State {
    const char* p;
    int line;
  };
  State save() const { return {p_, line_}; }
  void restore(const State& state) { p_ = state.p, line_ = state.line; }
  /// Skips to the start of the next line (the rest of this one, e.g. a solid's name).
  void skipLine() {
    while (p_ < end_ && *p_ != '\n') ++p_;
  }
  int line() const { return line_; }
  bool atEnd() {
    skipSpace();
    return p_ >= end_;
  }
  const char* position() const { return p_; }

 private:
  void skipSpace() {
    while (p_ < end_ && isTextSpace(*p_)) {
      if (*p_ == '\n') ++line_;
      ++p_;
    }
  }
  const char* p_;
  const char* end_;
  int line_ = 1;
};

}  // namespace aq::detail
