// The text of a `label`: {step}, {time} and {v_NAME} in it, each with an optional printf FORMAT
// ({time:%.2f}), replaced per frame; {{ and }} are literal braces (frame/annotations.h draws it).
#pragma once

#include <map>
#include <set>
#include <string>

namespace osao {

// Why a text cannot be drawn as it is ("" if it can): a control character, or bytes that are
// not UTF-8 (which the font has no glyph for: a row of boxes).
std::string drawn_text_problem(const std::string& text);

// Why a label's text cannot be formatted ("" if it can): drawn_text_problem, an unknown or
// unclosed {NAME}, or a FORMAT that is not one printf conversion of a number (%.2f, %8.3e, %g,
// %d).
std::string label_problem(const std::string& text);

// The names of the values {v_NAME} in a label's text (without v_), for the host to set.
std::set<std::string> label_values(const std::string& text);

// Whether a label's text has a {time} field.
bool label_has_time(const std::string& text);

// The label's text with its fields replaced: the step and time of the frame, and the values a
// host set (a name without one: "?").
std::string format_label(const std::string& text, long long step, double time,
                         const std::map<std::string, double>& values);

}  // namespace osao
