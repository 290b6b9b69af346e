// The output keywords (config/keywords.h): what a frame leaves on disk: the file pattern and
// format, the movie, the EXR channels, the PNG compression and the log.
#include "keywords.h"

#include "stream/image_stream.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <string>

namespace osao {

namespace {

// The frames' names go into the manifest, whose JSON holds UTF-8 only (other bytes become
// U+FFFD there, which names no file), and the viewer page fetches them by those names; the
// movie's is said in the log and messages. Refused here rather than mangled there.
void refuse_non_utf8(Cursor& c, const std::string& keyword, const std::string& name) {
  const size_t at = first_non_utf8(name);
  if (at == std::string::npos) return;
  char byte[8];
  std::snprintf(byte, sizeof byte, "0x%02X", static_cast<unsigned char>(name[at]));
  const std::string where = at == 0 ? "at its start" : "after '" + name.substr(0, at) + "'";
  c.fail("keyword '" + keyword + "': the file name is not UTF-8 (byte " + byte + " " + where +
         "), and the manifest and the viewer page name files in UTF-8; give a UTF-8 name");
}

// `output`
void read_output(Cursor& c, Settings& s) {
  std::string p = c.file_name("a file pattern like frames/img.*.png, or none");
  refuse_non_utf8(c, "output", p);
  s.write_images = p != "none";
  s.output_where = c.where();
  if (!s.write_images) {
    s.output.clear();
    return;
  }
  if (std::count(p.begin(), p.end(), '*') != 1)
    c.fail("keyword 'output': the pattern '" + p +
           "' needs exactly one '*', which becomes the step number (on a command line, "
           "quote the pattern so that the shell does not expand the '*')");
  if (p.find('/', p.find('*')) != std::string::npos)
    c.fail("keyword 'output': the '*' of '" + p +
           "' is in a directory name; put it in the file name, like frames/img.*.png");
  s.output = p;
}

// `movie`
void read_movie(Cursor& c, Settings& s) {
  // movie FILE fps N [view NAME]
  s.movie = c.file_name("a movie file like run.mp4");
  refuse_non_utf8(c, "movie", s.movie);
  if (s.movie[0] == '-')
    c.fail("keyword 'movie': the file name '" + s.movie +
           "' starts with '-', which ffmpeg would take as an option; write ./" + s.movie);
  if (c.word("fps N") != "fps") c.fail("keyword 'movie': write movie FILE fps N [view NAME]");
  s.movie_fps = int(c.integer("the frame rate (frames per second)", 1, 1000));
  s.movie_view.clear();
  if (c.has_value() && c.peek() == "view") {
    c.word("view");
    s.movie_view = c.word("the name of a view in `views`");
  }
}

// `format`: an extension, any that `output` takes (whether one is written is checked with it).
void read_format(Cursor& c, Settings& s) {
  std::string f = c.word("an image format like png, jpg, tif or exr");
  if (f[0] == '.') f.erase(0, 1);
  if (f.empty() || f.size() > 16 ||
      std::any_of(f.begin(), f.end(), [](unsigned char ch) { return !std::isalnum(ch); }))
    c.fail("keyword 'format' takes a file extension like png, jpg, tif or exr, got '" + f + "'");
  s.format = f;
  s.format_where = c.where();
}

// `compression`
void read_compression(Cursor& c, Settings& s) {
  s.compression = int(c.integer("the PNG deflate level (0 fastest to 12 smallest)", 0, 12));
}

}  // namespace

const KeywordTable& output_keywords() {
  static const KeywordTable h = {
      {"output", read_output},
      {"movie", read_movie},
      {"depth", [](Cursor& c, Settings& s) { s.depth_channel = c.yes_no(); }},
      {"format", read_format},
      {"compression", read_compression},
      {"ao_channel", [](Cursor& c, Settings& s) { s.ambient_channel = c.yes_no(); }},
      {"log",
       [](Cursor& c, Settings& s) { s.log = c.file_name("screen, host, none or a file name"); }},
  };
  return h;
}

}  // namespace osao
