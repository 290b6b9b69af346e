#include "label_text.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "stream/image_stream.h"

namespace osao {

namespace {

// One field of a label: {NAME} or {NAME:FORMAT}, at text[open] (the '{').
struct Field {
  std::string name, format;
  size_t end = 0;     // one past the '}'
  std::string error;  // why it is not a field, or ""
};

// `{{` or `}}` at text[i]: a literal brace, as in Python's format strings ("{{111}} facets").
bool escaped_brace(const std::string& text, size_t i) {
  return (text[i] == '{' || text[i] == '}') && i + 1 < text.size() && text[i + 1] == text[i];
}

Field field_at(const std::string& text, size_t open) {
  Field f;
  const size_t close = text.find('}', open);
  if (close == std::string::npos)
    return f.error = "a '{' without its '}' (write {{ for a literal '{')", f;
  const std::string inner = text.substr(open + 1, close - open - 1);
  const size_t colon = inner.find(':');
  f.name = inner.substr(0, colon);
  f.format = colon == std::string::npos ? "" : inner.substr(colon + 1);
  f.end = close + 1;
  const bool value = f.name.size() > 2 && f.name.compare(0, 2, "v_") == 0;
  if (f.name != "step" && f.name != "time" && !value)
    return f.error = "unknown field {" + f.name +
                     "} (write {step}, {time} or {v_NAME}; {{ and }} for literal braces)",
           f;
  if (f.format.empty()) return f;
  // One conversion: % [flags] [width] [.precision] and one of d i f F e E g G, nothing else.
  // Width and precision at most 99: the text is cut at 127 bytes anyway, and printf pads or
  // computes every digit asked for (`%.2147483647f`: 10 GB and 30 s a frame).
  size_t k = 0, longest = 0;
  auto digits = [&] {
    const size_t from = k;
    while (k < f.format.size() && std::isdigit(static_cast<unsigned char>(f.format[k]))) ++k;
    longest = std::max(longest, k - from);
  };
  if (f.format[k++] != '%') return f.error = "the format '" + f.format + "' must start with %", f;
  while (k < f.format.size() && std::string("-+ 0#").find(f.format[k]) != std::string::npos) ++k;
  digits();
  if (k < f.format.size() && f.format[k] == '.') ++k, digits();
  if (longest > 2)
    return f.error = "the format '" + f.format + "' has a width or precision over 99", f;
  if (k + 1 != f.format.size() || std::string("diFfEeGg").find(f.format[k]) == std::string::npos)
    return f.error = "the format '" + f.format +
                     "' is not one printf conversion of a number (like %.2f, %8.3e, %g or %d)",
           f;
  if (f.format.size() > 24) return f.error = "the format '" + f.format + "' is too long", f;
  return f;
}

std::string format_number(const Field& f, double v, bool integer) {
  if (!std::isfinite(v)) return "?";  // osao-render's time: a dump does not say
  char out[128];
  const std::string& fmt = f.format;
  if (fmt.empty())
    return integer ? std::to_string(static_cast<long long>(v)) : [&] {
      std::snprintf(out, sizeof out, "%g", v);
      return std::string(out);
    }();
  if ((fmt.back() == 'd' || fmt.back() == 'i') && !(std::abs(v) < 9.2e18)) {
    // Beyond a long long (1e300 with %d printed -9223372036854775808): the number as %g.
    std::snprintf(out, sizeof out, "%g", v);
  } else if (fmt.back() == 'd' || fmt.back() == 'i') {
    // As a long long (steps pass 2^31): the conversion gets its length modifier.
    const std::string wide = fmt.substr(0, fmt.size() - 1) + "ll" + fmt.back();
    std::snprintf(out, sizeof out, wide.c_str(), static_cast<long long>(std::llround(v)));
  } else {
    std::snprintf(out, sizeof out, fmt.c_str(), v);
  }
  return out;
}

// The names of the well-formed fields of a label's text ({step}, {time:%.2f}, {v_temp}, ...).
std::set<std::string> field_names(const std::string& text) {
  std::set<std::string> names;
  for (size_t i = 0; i < text.size(); ++i) {
    if (escaped_brace(text, i)) {
      ++i;
      continue;
    }
    if (text[i] != '{') continue;
    const Field f = field_at(text, i);
    if (f.error.empty()) names.insert(f.name), i = f.end - 1;
  }
  return names;
}

}  // namespace

std::string drawn_text_problem(const std::string& text) {
  for (unsigned char c : text)
    if (c < 32 || c == 127)
      return "holds a control character (byte " + std::to_string(c) + "); write it without one";
  const size_t at = first_non_utf8(text);
  if (at == std::string::npos) return "";
  char byte[8];
  std::snprintf(byte, sizeof byte, "0x%02X", static_cast<unsigned char>(text[at]));
  // LAMMPS (Debian's 2021 version) drops the first byte of each character it cannot replace
  // with ASCII, on every input line: fix osao is given what is left, and drew boxes.
  return std::string("is not UTF-8 (byte ") + byte + " " +
         (at == 0 ? "at its start" : "after '" + text.substr(0, at) + "'") +
         "): LAMMPS alters the non-ASCII characters of its input lines before fix osao reads "
         "them; put the text in a deck file, read with `deck FILE`, or write it in UTF-8";
}

std::string label_problem(const std::string& text) {
  if (std::string why = drawn_text_problem(text); !why.empty()) return "the text " + why;
  for (size_t i = 0; i < text.size(); ++i) {
    if (escaped_brace(text, i)) {
      ++i;
      continue;
    }
    if (text[i] == '}') return "a '}' without its '{' (write }} for a literal '}')";
    if (text[i] != '{') continue;
    const Field f = field_at(text, i);
    if (!f.error.empty()) return f.error;
    i = f.end - 1;
  }
  return "";
}

std::set<std::string> label_values(const std::string& text) {
  std::set<std::string> values;
  for (const std::string& name : field_names(text))
    if (name.compare(0, 2, "v_") == 0) values.insert(name.substr(2));
  return values;
}

bool label_has_time(const std::string& text) {
  return field_names(text).count("time") > 0;
}

std::string format_label(const std::string& text, long long step, double time,
                         const std::map<std::string, double>& values) {
  std::string out;
  for (size_t i = 0; i < text.size();) {
    if (escaped_brace(text, i)) {
      out += text[i];
      i += 2;
      continue;
    }
    if (text[i] != '{') {
      out += text[i++];
      continue;
    }
    const Field f = field_at(text, i);
    i = f.end;
    if (f.name == "step") {
      out += format_number(f, double(step), true);
    } else if (f.name == "time") {
      out += format_number(f, time, false);
    } else {
      auto v = values.find(f.name.substr(2));
      out += v == values.end() ? "?" : format_number(f, v->second, false);
    }
  }
  return out;
}

}  // namespace osao
