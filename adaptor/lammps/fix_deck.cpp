/* The fix osao line as osao deck text: see fix_deck.h. */
#include "fix_deck.h"

#include <cctype>
#include <cstdlib>

namespace osao_fix {

namespace {

// The argument for a message: control characters shown as '?', long ones cut.
std::string shown(const std::string &arg)
{
  std::string s = arg.size() > 60 ? arg.substr(0, 60) + "..." : arg;
  for (char &ch : s)
    if (static_cast<unsigned char>(ch) < 32 || ch == 127) ch = '?';
  return s;
}

}    // namespace

namespace {

bool is_number(const std::string &w)
{
  char *end = nullptr;
  std::strtod(w.c_str(), &end);
  return !w.empty() && *end == '\0';
}

// dump image's `amap LO HI STYLE DELTA N ENTRY...` from args[i] ("amap") on: LO and HI (numbers,
// or min max for the range of the first frame); returns the index after the last entry.
size_t read_amap(const std::vector<std::string> &args, size_t i, std::string &lo, std::string &hi)
{
  const std::string usage = " (amap LO HI STYLE DELTA N ENTRY..., as dump_modify amap)";
  if (i + 5 >= args.size()) throw FixLineError("'amap' needs LO HI STYLE DELTA N" + usage);
  lo = args[i + 1], hi = args[i + 2];
  const std::string &style = args[i + 3];
  if ((lo != "min" && !is_number(lo)) || (hi != "max" && !is_number(hi)))
    throw FixLineError("'amap': LO and HI must be numbers or min max, got '" + shown(lo) + " " +
                       shown(hi) + "'" + usage);
  if ((lo == "min") != (hi == "max"))
    throw FixLineError("'amap': give both bounds as numbers, or min max for the range of the "
                       "first frame" +
                       usage);
  if (style.size() != 2 || std::string("cds").find(style[0]) == std::string::npos)
    throw FixLineError("'amap': STYLE must be c, d or s then a or f, got '" + shown(style) + "'" +
                       usage);
  const std::string &count = args[i + 5];
  const long n = std::strtol(count.c_str(), nullptr, 10);
  if (!is_number(count) || n < 1 || n > 1000)
    throw FixLineError("'amap': N must be the number of entries (1..1000), got '" + shown(count) +
                       "'" + usage);
  const size_t per_entry = style[0] == 'c' ? 2 : style[0] == 'd' ? 3 : 1;
  const size_t end = i + 6 + per_entry * size_t(n);
  if (end > args.size())
    throw FixLineError("'amap': " + count + " entries need " + std::to_string(per_entry * n) +
                       " words after N" + usage);
  return end;
}

}    // namespace

FixLine split_fix_line(const std::vector<std::string> &args)
{
  FixLine line;
  std::string amap_lo, amap_hi;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "amap") {
      i = read_amap(args, i, amap_lo, amap_hi) - 1;
      continue;
    }
    // `opacity GROUP A`: a LAMMPS group name starts with a letter or '_', a type range not.
    if (args[i] == "opacity" && i + 2 < args.size() && !args[i + 1].empty() &&
        (std::isalpha(static_cast<unsigned char>(args[i + 1][0])) || args[i + 1][0] == '_')) {
      const double a = std::strtod(args[i + 2].c_str(), nullptr);
      if (!is_number(args[i + 2]) || !(a >= 0 && a <= 1))
        throw FixLineError("'opacity " + shown(args[i + 1]) +
                           "': the opacity must be a number "
                           "from 0 (not drawn) to 1 (opaque), got '" +
                           shown(args[i + 2]) + "'");
      line.group_opacity.push_back({args[i + 1], float(a)});
      i += 2;
      continue;
    }
    if (args[i] != "deck") {
      line.rest.push_back(args[i]);
      continue;
    }
    if (i + 1 >= args.size()) throw FixLineError("'deck' needs a file name");
    if (!line.deck_file.empty()) throw FixLineError("give 'deck' once");
    line.deck_file = args[++i];
    if (line.deck_file.empty()) throw FixLineError("'deck' needs a file name, not an empty word");
  }
  // color_by Q MAP MIN MAX: amap's bounds for MIN MAX, its `min max` as osao's `auto` (the
  // range from the first frame); `auto` itself osao reads as it is.
  std::vector<std::string> &r = line.rest;
  bool amap_used = amap_lo.empty();
  for (size_t i = 0; i + 3 < r.size(); ++i) {
    if (r[i] != "color_by" || r[i + 3] == "auto" || amap_lo.empty() || i + 4 >= r.size()) continue;
    if (amap_lo == "min") r[i + 3] = "auto", r.erase(r.begin() + long(i) + 4);
    else r[i + 3] = amap_lo, r[i + 4] = amap_hi;
    amap_used = true;
    line.notes.push_back("amap: its bounds are the range of color_by; its colours are not "
                         "used (color_by's MAP colours the atoms)");
  }
  if (!amap_used)
    throw FixLineError("'amap' sets the range of color_by: add color_by Q MAP MIN MAX (MAP "
                       "viridis, plasma, coolwarm or grey) to the fix line");
  return line;
}

std::string deck_word(const std::string &arg)
{
  bool plain = !arg.empty();
  for (char ch : arg) {
    const unsigned char byte = static_cast<unsigned char>(ch);
    if ((byte < 32 && ch != '\t') || byte == 127)
      throw FixLineError("the fix-line value '" + shown(arg) +
                         "' holds a control character (byte " + std::to_string(byte) +
                         "); write each value on one line, without one");
    if (ch == '"')
      throw FixLineError("the fix-line value '" + shown(arg) +
                         "' holds a double quote, which an osao value cannot hold; remove it");
    if (ch == ' ' || ch == '\t' || ch == '#' || ch == '\'' || ch == '&') plain = false;
  }
  // LAMMPS left a quoted ${X} alone; osao's deck would take X from the environment.
  if (arg.find("${") != std::string::npos) {
    throw FixLineError("the fix-line value '" + shown(arg) +
                       "' holds '${', which osao would replace from the environment; write the "
                       "value itself (LAMMPS replaces an unquoted ${X} with its variable X)");
  }
  return plain ? arg : "\"" + arg + "\"";
}

std::string partition_file(const std::string &path, const std::string &partition, bool pattern)
{
  if (partition.empty() || path == "none") return path;    // `output none`: no files to name
  const size_t name = path.find_last_of('/') + 1;          // npos + 1 = 0: no directory
  size_t at = pattern ? path.find('*', name) : path.find_last_of('.');
  if (at == std::string::npos || at < name) at = path.size();    // no step, or no extension
  const bool after_separator =
      at == name || path[at - 1] == '.' || path[at - 1] == '_' || path[at - 1] == '-';
  if (pattern && at < path.size())
    return path.substr(0, at) + (after_separator ? "" : ".") + partition + "." + path.substr(at);
  return path.substr(0, at) + "." + partition + path.substr(at);
}

FixDeck fix_deck(long long every, const std::string &pattern, bool two_d,
                 const std::string &deck_file, const std::vector<std::string> &rest,
                 const std::string &partition)
{
  FixDeck deck;
  // dump image's defaults, so that a picture beside its differs only where osao draws better:
  // its colours by type (cycling through six) and the box.
  std::string defaults = "log host schedule caller color * red/green/blue/yellow/aqua/cyan box yes";
  // 2-D: from above as dump image, but the box fills the picture (dump image leaves it half).
  if (two_d) defaults += " view 0 0 up 0 1 0 zoom box";
  std::string line;
  for (size_t i = 0; i < rest.size(); ++i) {
    std::string arg = rest[i];
    if (i > 0 && (rest[i - 1] == "output" || rest[i - 1] == "movie"))
      arg = partition_file(arg, partition, rest[i - 1] == "output");
    line += (line.empty() ? "" : " ") + deck_word(arg);
  }
  const std::string own_pattern = partition_file(pattern, partition, true);
  // Each part named by a #line directive, so osao's messages say where the user wrote it.
  deck.text = "#line 0 \"the fix's N argument\"\nevery " + std::to_string(every) +
              "\n#line 0 \"the fix's PATTERN argument\"\noutput " + deck_word(own_pattern) +
              "\n#line 0 \"the fix's defaults\"\n" + defaults + "\n#line 0 \"the fix line\"\n" +
              (deck_file.empty() ? "" : "deck " + deck_word(deck_file) + "\n") + line + "\n";
  return deck;
}

}    // namespace osao_fix
